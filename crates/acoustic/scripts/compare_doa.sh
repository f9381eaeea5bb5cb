#!/usr/bin/env bash
# Our bearing estimator beside ../shared/peers/doa_bench.py's on the same synthetic pings
# (crates/acoustic/README.md): the peer dumps its dataset, our example estimates every window
# and writes `trial,az_deg,ms`, the peer scores that, then runs its own estimators on the same
# data (same seeds). PYTHON: a python with numpy, scipy and pyroomacoustics.
set -euo pipefail
cd "$(dirname "$0")/../../.."
PY=${PYTHON:-python3}
peer=../shared/peers/doa_bench.py
snr=(-20 -15 -10 -5 0 10)
f0=(25000 30000 35000 40000)
trials=${TRIALS:-200}
dir=$(mktemp -d)
"$PY" "$peer" dump --out "$dir/ds.npz" --snr "${snr[@]}" --f0 "${f0[@]}" --trials "$trials"
"$PY" crates/acoustic/scripts/npz_to_raw.py "$dir/ds.npz" "$dir/ds"
cargo run -q --release -p robotx-acoustic --example doa_peer -- "$dir/ds" > "$dir/ours.csv"
echo "== robotx-acoustic"
"$PY" "$peer" score --data "$dir/ds.npz" --estimates "$dir/ours.csv"
echo "== peers"
"$PY" "$peer" run --snr "${snr[@]}" --f0 "${f0[@]}" --trials "$trials" --algos das_nb phase_ls gcc_ls xcorr_ls MUSIC SRP NormMUSIC
rm -rf "$dir"
