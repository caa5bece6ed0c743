#!/usr/bin/env bash
# The README's first command: install, build, and run the main job embedded
# (no server), ending in plots. The main job is the paper's coupled scene
# (example `paper`: sound -> bubbles from 0, 54 clusters released at
# 0.12 ms, to 0.25 ms) for both of its interfacial energies, gamma = 0.2 and
# 2.0 J/m2. The second run replays the acoustic stage the first one stored
# (out/acoustic-cache): only the particles differ between them. Ends with
# the comparison with the paper (its Table VI and cluster matrix) in
# out/paper-comparison.md.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/build.sh
mkdir -p out
cli=build/client_cli/sonodem
$cli scene example paper > out/paper-gamma0.2.json
sed 's/"surface_energy_j_m2": 0.2/"surface_energy_j_m2": 2.0/' out/paper-gamma0.2.json > out/paper-gamma2.0.json
grep -q '"surface_energy_j_m2": 2.0' out/paper-gamma2.0.json
for gamma in 0.2 2.0; do
  echo "== paper, gamma = $gamma J/m2"
  $cli run out/paper-gamma$gamma.json --out out/paper-gamma$gamma.h5 --acoustic-cache out/acoustic-cache
  $cli plot out/paper-gamma$gamma.h5 -o out/paper-gamma$gamma.png
done
/usr/bin/python3 bench/paper_comparison.py out/paper-gamma0.2.h5 out/paper-gamma2.0.h5 | tee out/paper-comparison.md
echo "main job done: out/paper-gamma{0.2,2.0}.h5; plots out/paper-gamma{0.2,2.0}.png, *_clusters.png (the cluster matrix), *_pressure_map.png; the comparison with the paper: out/paper-comparison.md"
