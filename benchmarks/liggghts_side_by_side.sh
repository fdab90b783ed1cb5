#!/bin/bash
# Side by side with LIGGGHTS 3.8 (Debian package `liggghts`) on the reference decks of
# ../shared/reference/liggghts: the 330 um pour (2 MPI ranks), the settled-bed throughput of
# in.speed on 1 and 2 ranks, and our engine on the same bed and the same 2 cores.
# Run on an otherwise idle machine from the repository root with the venv active:
#     bash benchmarks/liggghts_side_by_side.sh runs/side
# With WITH23=1 it also pours the 23 um box in both codes with N = 4000 (below the ~4300 at which
# the box is full: LIGGGHTS keeps inserting into a full box) and analyses both beds.
# Results: OUT/*.time, OUT/*.out, OUT/*_structure.json; the numbers go into BENCHMARKS.md.
set -euo pipefail
OUT=${1:-runs/side}
REF=${REF:-../shared/reference/liggghts}
mkdir -p "$OUT"
rm -rf "$OUT/deck" && cp -r "$REF" "$OUT/deck" && mkdir -p "$OUT/deck/post"
MPI="mpirun --allow-run-as-root --oversubscribe"
DT=5.4e-7   # 0.1 t_Rayleigh at E = 72 MPa (E/1000), D = 330 um, as the pour deck computes
( cd "$OUT/deck" && { time $MPI -np 2 liggghts -in in.pour -var D 330e-6 -var E 72e6 \
    -var N 4500 -var tag d330 > ../pour330.out 2>&1 ; } 2> ../pour330.time )
for NP in 1 2; do
  ( cd "$OUT/deck" && { time $MPI -np $NP liggghts -in in.speed -var restart post/d330.restart \
      -var D 330e-6 -var E 72e6 -var dt $DT -var nsteps 20000 > ../speed_np$NP.out 2>&1 ; } \
      2> ../speed_np$NP.time )
done
particlebed analyze "$OUT/deck/post/d330_final.dump" --json > "$OUT/liggghts330_structure.json"
{ time particlebed pack --diameter 330e-6 --out "$OUT/ours330" --json --no-progress \
    > "$OUT/ours330.json" ; } 2> "$OUT/ours330.time"
for T in 1 2; do
  NUMBA_NUM_THREADS=$T python benchmarks/dem_throughput.py "$OUT/ours330/packing.csv" \
      --steps 20000 > "$OUT/ours_throughput_t$T.out"
done
if [ "${WITH23:-0}" = 1 ]; then
  ( cd "$OUT/deck" && { time $MPI -np 2 liggghts -in in.pour -var D 23e-6 -var E 72e6 \
      -var N 4000 -var maxchunks 12 -var tag d23n4000 > ../pour23.out 2>&1 ; } 2> ../pour23.time )
  particlebed analyze "$OUT/deck/post/d23n4000_final.dump" --json > "$OUT/liggghts23_structure.json"
  { time particlebed pack --diameter 23e-6 --particles 4000 --speed-tolerance 1e-3 \
      --out "$OUT/ours23" --json \
      --no-progress > "$OUT/ours23.json" ; } 2> "$OUT/ours23.time"
fi
grep -h "Loop time" "$OUT"/speed_np*.out || true
cat "$OUT"/ours_throughput_t*.out
