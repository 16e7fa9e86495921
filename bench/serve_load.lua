-- wrk script for bench/serve_load.sh: POSTs the body in $SV_BODY to the path in $SV_PATH and
-- prints one machine-readable RESULT line (requests, errors, p50 ms, p99 ms, requests/s).
local f = assert(io.open(os.getenv("SV_BODY"), "rb"))
wrk.method = "POST"
wrk.path = os.getenv("SV_PATH")
wrk.body = f:read("*a")
f:close()
wrk.headers["Content-Type"] = "application/json"
-- SV_INM: sent as If-None-Match (the 304 rows). SV_DISTINCT=1: every request differs (the first
-- seed's x moved by 1e-6 px per request), so that neither the render cache nor an ETag answers it.
local inm = os.getenv("SV_INM")
if inm and inm ~= "" then wrk.headers["If-None-Match"] = inm end
local distinct = os.getenv("SV_DISTINCT") == "1"
local body = wrk.body
local counter = 0
-- Each wrk thread has its own Lua state: a thread id keeps their bodies apart.
local threads = 0
function setup(thread)
  threads = threads + 1
  thread:set("tid", threads)
end
if distinct then
  request = function()
    counter = counter + 1
    local k = counter * 64 + (tid or 0)
    local b = body:gsub('"x": ?(-?[%d%.]+)', function(v)
      return string.format('"x": %.7f', tonumber(v) + k * 1e-6)
    end, 1)
    return wrk.format(nil, nil, nil, b)
  end
end

local non2xx = 0
response = function(status, headers, body)
  if (status < 200 or status > 299) and status ~= 304 then non2xx = non2xx + 1 end
end

done = function(summary, latency, requests)
  local e = summary.errors
  local errors = e.connect + e.read + e.write + e.timeout + e.status
  io.write(string.format("RESULT %d %d %.2f %.2f %.1f\n", summary.requests, errors,
                         latency:percentile(50) / 1000.0, latency:percentile(99) / 1000.0,
                         summary.requests / (summary.duration / 1e6)))
end
