#!/usr/bin/env bash
# The runtime image's package closure (README, "Deploy"): the packages that
# `deploy/install-deps.sh --runtime` installs on top of debian:bookworm-slim, with everything they
# depend on (recommends left out, as the script installs), and their installed size. apt resolves
# the dependencies against an empty package database (-s: nothing is installed), and the base is
# resolved the same way from Debian's Essential and Priority: required packages (what the slim
# image is made of), so the figure is what the runtime stage adds. Needs `apt-get update` once.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
mapfile -t runtime < <(sed -n '/^runtime_packages=(/,/^)/p' "$root/deploy/install-deps.sh" |
  sed '1d;$d' | tr ' ' '\n' | sed '/^$/d')
python3 - "${runtime[@]}" <<'PY'
import re, subprocess, sys, tempfile

def resolve(pkgs):
    with tempfile.NamedTemporaryFile() as empty:
        r = subprocess.run(["apt-get", "-s", "-o", f"Dir::State::status={empty.name}",
                            "-o", "Debug::NoLocking=1", "install", "--no-install-recommends"] + pkgs,
                           capture_output=True, text=True)
    names = set(re.findall(r"^Inst (\S+)", r.stdout, re.M))
    if not names:
        sys.exit("runtime-closure: apt could not resolve: " + r.stderr[-2000:])
    return names

def sizes(names):
    out = subprocess.run(["apt-cache", "show", "--no-all-versions"] + sorted(names),
                         capture_output=True, text=True).stdout
    size, cur = {}, None
    for line in out.splitlines():
        if line.startswith("Package: "):
            cur = line.split()[1]
        elif line.startswith("Installed-Size: ") and cur:
            size[cur] = int(line.split()[1])  # KiB
    return size

avail = subprocess.run(["apt-cache", "dumpavail"], capture_output=True, text=True).stdout
base = sorted({m.group(1) for block in avail.split("\n\n")
               if (m := re.search(r"^Package: (\S+)", block, re.M))
               and re.search(r"^(Essential: yes|Priority: required)", block, re.M)})
base_set = resolve(base)
added = resolve(base + sys.argv[1:]) - base_set
size = sizes(added)
print(f"runtime-closure: {len(sys.argv) - 1} packages listed, {len(added)} installed beyond the base "
      f"({len(base_set)} packages), {sum(size.values()) / 1024:.0f} MiB installed")
for name, kib in sorted(size.items(), key=lambda x: -x[1])[:10]:
    print(f"  {name:32s} {kib / 1024:6.1f} MiB")
PY
