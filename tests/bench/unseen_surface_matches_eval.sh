#!/usr/bin/env bash
# Usage: unseen_surface_matches_eval.sh BUILD_DIR WORK_DIR (see CMakeLists.txt).
set -euo pipefail
build=$1 work=$2
rm -rf "$work" && mkdir -p "$work"
"$build/bin/sparseview" synth --preset house-occluded --views 4 --noise 0.25 --seed 3 \
  --out "$work/scene" >/dev/null
"$build/bin/sparseview" eval "$work/scene" --sources others --out "$work/eval" >/dev/null 2>&1
"$build/bin/sv_unseen_surface" --preset house-occluded --views 4 --noise 0.25 --seed 3 \
  --renders "$work/eval" >"$work/table.md"
python3 - "$work/eval/eval.json" "$work/table.md" <<'PY'
import json, re, sys
views = {v["view"]: v for v in json.load(open(sys.argv[1]))["views"]}
rows = {}
text = open(sys.argv[2]).read()
assert "Where the errors lie" in text, "no attribution table"
for line in text.split("Where the errors lie", 1)[1].splitlines():
    m = re.match(r"\| (\d+) \| (.+?) \| ([0-9.]+)%? \| ([0-9.]+)% \| ([0-9.]+)% \| ([0-9.]+)% \|", line)
    if m and m.group(2) != "class":
        rows.setdefault(int(m.group(1)), []).append(m.groups()[1:])
assert sorted(rows) == sorted(views), f"views {sorted(rows)} against eval's {sorted(views)}"
for k, v in views.items():
    total = [r for r in rows[k] if r[0].startswith("all")]
    classes = [r for r in rows[k] if not r[0].startswith("all")]
    assert len(total) == 1 and len(classes) == 4, rows[k]
    px = int(re.search(r"\((\d+) px\)", total[0][0]).group(1))
    assert px == v["hull_px"], f"view {k}: hull {px} px, eval {v['hull_px']}"
    gross = float(total[0][2])
    assert abs(gross - 100 * v["gross"]) < 0.006, f"view {k}: gross {gross}%, eval {100 * v['gross']:.3f}%"
    for col, name in ((1, "hull"), (3, "gross"), (4, "squared error")):
        s = sum(float(r[col]) for r in classes)
        assert abs(s - 100) < 0.3, f"view {k}: class shares of {name} add to {s}%"
print(f"unseen_surface: {len(views)} views, hull and gross as eval's")
PY
