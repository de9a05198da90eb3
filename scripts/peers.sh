#!/usr/bin/env bash
# mpmsph next to its peers, timed in one run on this machine:
#   PySPH's colliding elastic rings   vs  scenes/peers/pysph_rings.toml
#   Taichi's 2-D elastic block        vs  scenes/peers/taichi_block.toml
# on 1 thread and on every core. Prints one table (ns per particle-step,
# median of 3 runs each) and writes it to target/peers.md.
#
#   PEERS=../shared/peers scripts/peers.sh      # the peer harness (installed on first use, ~6 min)
#   SKIP_PEERS=1 scripts/peers.sh               # mpmsph only
set -euo pipefail
cd "$(dirname "$0")/.."
PEERS=$(cd "${PEERS:-../shared/peers}" && pwd)
CORES=$(nproc)
cargo build --release --quiet
out=target/peers-run
mkdir -p "$out"

median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }

# ns per particle-step of one mpmsph scene on $1 threads (median of 3 runs).
mpmsph() {
    local scene=$1 threads=$2
    for _ in 1 2 3; do
        target/release/mpmsph run "$scene" --threads "$threads" --out "$out/$(basename "$scene" .toml)" > /dev/null
        python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); print(round(1e9/s["particle_steps_per_s"]))' \
            "$out/$(basename "$scene" .toml)/summary.json"
    done | median
}

# ns per particle-step from a peer's RESULT line.
result() { grep -o 'ns_per_particle_step=[0-9.e+-]*' | tail -n 1 | cut -d= -f2 | xargs printf '%.0f'; }

rows=()
row() { rows+=("| $1 | $2 | $3 | $4 |"); }

if [ -z "${SKIP_PEERS:-}" ]; then
    [ -x "$PEERS/.venv/bin/python" ] || bash "$PEERS/install.sh"
    py="$PEERS/.venv/bin/python"
    row "PySPH rings (17,592 particles, EPEC)" 1 \
        "$( (cd "$PEERS" && OMP_NUM_THREADS=1 "$py" pysph_bench.py --steps 200 --repeats 3) | result)" "peer"
    row "PySPH rings --openmp" "$CORES" \
        "$( (cd "$PEERS" && OMP_NUM_THREADS=$CORES "$py" pysph_bench.py --steps 200 --repeats 3 --openmp) | result)" "peer"
    row "Taichi block f64, serial P2G (65,536 particles)" 1 \
        "$( (cd "$PEERS" && "$py" taichi_mpm_bench.py --log2n 16 --steps 500 --threads 1 --scatter serial --f64) | result)" "peer"
    row "Taichi block f32, atomic P2G" "$CORES" \
        "$( (cd "$PEERS" && "$py" taichi_mpm_bench.py --log2n 16 --steps 500 --threads "$CORES" --scatter atomic) | result)" "peer"
fi
for t in 1 "$CORES"; do
    row "mpmsph rings (scenes/peers/pysph_rings.toml)" "$t" "$(mpmsph scenes/peers/pysph_rings.toml "$t")" "mpmsph"
done
# The rings with one force loop per step instead of the peer's two.
sed 's/^integrator = .*/integrator = "symplectic-euler"/' scenes/peers/pysph_rings.toml > "$out/pysph_rings_se.toml"
for t in 1 "$CORES"; do
    row "mpmsph rings, symplectic Euler" "$t" "$(mpmsph "$out/pysph_rings_se.toml" "$t")" "mpmsph"
done
for t in 1 "$CORES"; do
    row "mpmsph block (scenes/peers/taichi_block.toml)" "$t" "$(mpmsph scenes/peers/taichi_block.toml "$t")" "mpmsph"
done

{
    echo "Measured $(date -u +%Y-%m-%d) on $(lscpu | sed -n 's/^Model name: *//p'), $CORES cores."
    echo
    echo "| case | threads | ns per particle-step | code |"
    echo "|---|---|---|---|"
    printf '%s\n' "${rows[@]}"
} | tee target/peers.md
