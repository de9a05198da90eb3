#!/usr/bin/env bash
# Build the mdBook and fail on anything mdbook only logs: ERROR or WARN lines,
# unexpanded {{#include}} in the HTML, and include anchors that do not exist.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v mdbook > /dev/null; then
    cargo install mdbook --locked --version 0.5.4 --no-default-features --features search
fi
status=0
log=$(mktemp)
mdbook build book > "$log" 2>&1 || status=$?
cat "$log"
if [ "$status" -ne 0 ]; then echo "mdbook failed"; exit 1; fi
if grep -E "ERROR|WARN" "$log"; then echo "mdbook logged an error or warning"; exit 1; fi
if grep -rl "{{#include" book/book --include=*.html; then echo "unexpanded include in the book"; exit 1; fi
# Every {{#include file:anchor}} must name an anchor that exists in the file.
fail=0
while IFS= read -r line; do
    md=${line%%:*}
    spec=$(sed -E 's/.*\{\{#include ([^}]*)\}\}.*/\1/' <<< "${line#*:}")
    file=${spec%%:*}
    anchor=${spec#*:}
    target="$(dirname "$md")/$file"
    if [ ! -f "$target" ]; then echo "$md: missing include target $target"; fail=1; continue; fi
    if [ "$anchor" != "$spec" ] && ! grep -q "ANCHOR: $anchor\$" "$target"; then
        echo "$md: anchor '$anchor' not found in $target"; fail=1
    fi
done < <(grep -rHo "{{#include [^}]*}}" book/src || true)
exit $fail
