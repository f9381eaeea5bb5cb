#!/usr/bin/env bash
# Algorithm 1 beside the Open3D peers, on this machine in one run (crates/lidar/README.md).
# Needs the peers' venv: python3 -m venv peers-venv && peers-venv/bin/pip install numpy scipy open3d
# (Open3D also wants libusb-1.0-0 and libgomp1 from apt). PEERS_PY overrides the interpreter.
set -euo pipefail
cd "$(dirname "$0")/../../.."
PY="${PEERS_PY:-../peers-venv/bin/python}"
PEERS=../shared/peers
echo "== robotx-lidar (cargo bench -p robotx-lidar --bench algorithm1)"
cargo bench -p robotx-lidar --bench algorithm1 2>&1 | grep -E "^[a-z_0-9]+|time:|points:" | grep -v Benchmarking
echo "== Open3D: decode_velodyne_pcap.py hdl32_example.pcap --model hdl32 --bench"
"$PY" "$PEERS/decode_velodyne_pcap.py" ../shared/data/lidar/hdl32_example.pcap --model hdl32 --bench
echo "== Open3D / SciPy: bench_lidar.py"
"$PY" "$PEERS/bench_lidar.py"
