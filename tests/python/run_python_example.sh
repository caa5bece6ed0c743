#!/usr/bin/env bash
# Test driver for the Python example: a real server on a free loopback
# port, the example scene, the Python client; checks R_max against the
# bounds a 10 um bubble at 0.1 MPa must respect.
# Usage: run_python_example.sh SERVER_BIN CLI_BIN STUBS_DIR SCRIPT
set -euo pipefail
server_bin=$1 cli_bin=$2 stubs=$3 script=$4
# Debian's interpreter, which has python3-grpcio (a pyenv or venv python3
# earlier on PATH may not).
python=${SONODEM_PYTHON:-/usr/bin/python3}
work=$(mktemp -d)
trap 'kill "$server_pid" 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$work"' EXIT
# With a token, as a shared server would have: the example sends it.
printf 'sha256:%s py-user\n' "$(printf %s py-example-token | sha256sum | cut -c1-64)" > "$work/tokens"
"$server_bin" --listen 127.0.0.1:0 --data-dir "$work/data" --port-file "$work/port" \
  --auth-tokens "$work/tokens" > "$work/server.log" 2>&1 &
server_pid=$!
for _ in $(seq 200); do [ -s "$work/port" ] && break; sleep 0.05; done
[ -s "$work/port" ] || { echo "server did not start"; cat "$work/server.log"; exit 1; }
"$cli_bin" scene example single-bubble > "$work/scene.json"
out=$(SONODEM_TOKEN=py-example-token "$python" "$script" --server "127.0.0.1:$(cat "$work/port")" --stubs "$stubs" --scene "$work/scene.json")
echo "$out"
r_max=$(echo "$out" | awk '/^R_max_m/ {print $2}')
# R0 = 10 um grows under 0.15 MPa rarefaction but stays below 20 um far
# below the inertial threshold (~0.2 MPa for this bubble).
"$python" - "$r_max" <<'PY'
import sys
r = float(sys.argv[1])
assert 1.0e-5 < r < 2.0e-5, f"R_max {r} outside (1e-5, 2e-5)"
print("python example: 1 passed, 0 failed")
PY
