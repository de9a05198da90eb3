#!/usr/bin/env bash
# Memory per particle: peak resident memory of `BIN run` on an elastic block
# at rest (a few steps), at two resolutions; the difference over the
# difference in particles is the bytes each particle costs, free of the
# binary's and the thread pool's fixed share. One line per dimension and
# method (SPH, MPM, coupled `consistent` with SPH in the middle).
#
#   scripts/memory.sh target/release/mpmsph [OLD_BINARY ...]
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
scene() { # dimension spacing method
    local d=$1 dp=$2 method=$3 hi lo region
    case $d in 2) lo="[0.0, 0.0]"; hi="[1.0, 1.0]"; region="{ box = { lo = [0.3, -1.0], hi = [0.7, 2.0] } }" ;;
               3) lo="[0.0, 0.0, 0.0]"; hi="[1.0, 1.0, 1.0]"; region="{ box = { lo = [0.3, -1.0, -1.0], hi = [0.7, 2.0, 2.0] } }" ;; esac
    local default=$method
    [ "$method" = coupled ] && default=mpm
    cat <<TOML
name = "memory"
dimension = $d
default_scheme = "$default"
[grid]
cell = $(python3 -c "print(2*$dp)")
pad_cells = 1.0
[materials.steel]
model = "linear_elastic"
young = 2.0e11
poisson = 0.3
density = 7850.0
[[bodies]]
material = "steel"
spacing = $dp
shape = { box = { lo = $lo, hi = $hi } }
TOML
    if [ "$method" = coupled ]; then printf '[[regions]]\nscheme = "sph"\nshape = %s\n' "$region"; fi
    printf '[numerics]\ncoupling = "consistent"\n[run]\nsteps = 3\n'
}
peak() { # binary scene -> kB
    /usr/bin/time -f %M "$1" --threads 1 run "$2" --out "$tmp/out" > /dev/null 2> "$tmp/time" || { echo "run failed: $2" >&2; cat "$tmp/time" >&2; exit 1; }
    tail -1 "$tmp/time"
}
particles() { # dimension spacing
    python3 -c "print(round(1/$2)**$1)"
}
printf '%-4s %-8s %10s %10s' D method small large
for bin in "$@"; do printf ' %18s' "$(basename "$bin") B/particle"; done
echo
for d in 2 3; do
    if [ $d = 2 ]; then small=0.005; large=0.0025; else small=0.04; large=0.025; fi
    for method in sph mpm coupled; do
        scene $d $small $method > "$tmp/s.toml"
        scene $d $large $method > "$tmp/l.toml"
        ns=$(particles $d $small); nl=$(particles $d $large)
        printf '%-4s %-8s %10s %10s' "$d" "$method" "$ns" "$nl"
        for bin in "$@"; do
            ks=$(peak "$bin" "$tmp/s.toml"); kl=$(peak "$bin" "$tmp/l.toml")
            printf ' %18.0f' "$(python3 -c "print(($kl - $ks) * 1024 / ($nl - $ns))")"
        done
        echo
    done
done
