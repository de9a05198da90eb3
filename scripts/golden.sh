#!/usr/bin/env bash
# Golden results of a refactoring: runs every scene file for a fixed number of
# steps and prints one line per scene with the SHA-256 of its checkpoint (the
# whole state, bit for bit) and of its summary without wall times, then the
# `validate` table without timings. Two binaries give the same output iff the
# move kept every bit:
#
#   scripts/golden.sh target/release/mpmsph > before.txt
#   ... change ...
#   scripts/golden.sh target/release/mpmsph > after.txt && diff before.txt after.txt
#
# STEPS (default 200) bounds each run; VALIDATE=0 skips the validation table.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/mpmsph}
steps=${STEPS:-200}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for s in scenes/*.toml scenes/hard/*.toml scenes/peers/*.toml; do
    out="$tmp/$(basename "$s" .toml)"
    "$bin" --threads 2 run "$s" --out "$out" --until-step "$steps" --checkpoint-every "$steps" > /dev/null 2>&1 || true
    cp_hash=$(sha256sum "$out/checkpoint.bin" 2>/dev/null | cut -c1-16 || echo none)
    # Wall times and per-stage timings are the only fields that may differ.
    sum_hash=$(python3 - "$out/summary.json" "$out" <<'EOF' 2>/dev/null || echo none
import json, sys, hashlib
def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if not any(w in k for w in ("wall", "stage", "seconds", "per_s", "elapsed"))}
    if isinstance(o, list):
        return [strip(v) for v in o]
    if isinstance(o, str):
        return o.replace(sys.argv[2], "OUT")
    return o
s = json.load(open(sys.argv[1]))
print(hashlib.sha256(json.dumps(strip(s), sort_keys=True).encode()).hexdigest()[:16])
EOF
)
    echo "$s checkpoint=$cp_hash summary=$sum_hash"
done
if [ "${VALIDATE:-1}" != 0 ]; then
    "$bin" --threads 2 validate 2>&1 | sed -E 's/[0-9.]+ ?s\b//g'
fi
