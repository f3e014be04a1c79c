#!/usr/bin/env bash
# Depth previews of real CC0 panoramas (Poly Haven, from the npm package @pmndrs/assets 1.7.0)
# from one or more models side by side: the comparison of the default model with the one before it
# in docs/depth-model.md ("Real photos").
#
#   scripts/real-previews.sh OUT.jpg [WEIGHTS ...]
#
# Decodes the interiors and parks of the package (apartment, lobby, hall, workshop, warehouse,
# park) beside the three bundled samples, then runs `examples/depth_sheet.rs` (photo, then one
# whole-sphere depth preview per model; the bundled model without WEIGHTS). Needs npm and
# python3; the package is fetched into a temporary folder.
set -euo pipefail
out=${1:?usage: scripts/real-previews.sh OUT.jpg [WEIGHTS ...]}
shift
root=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
(cd "$tmp" && npm pack --silent @pmndrs/assets@1.7.0 >/dev/null && tar xzf pmndrs-assets-1.7.0.tgz)
panos=("$root"/assets/samples/{venice,city,forest}.exr)
for name in apartment lobby hall workshop warehouse park; do
  python3 - "$tmp/package/hdri/$name.exr.js" "$tmp/$name.exr" <<'PY'
import base64, re, sys
text = open(sys.argv[1]).read()
data = re.search(r"base64,([A-Za-z0-9+/=]+)", text)
if data is None:
    sys.exit(f"{sys.argv[1]}: no base64 data URL")
open(sys.argv[2], "wb").write(base64.b64decode(data.group(1)))
PY
  panos+=("$tmp/$name.exr")
done
models=()
for w in "$@"; do models+=(--model "$w"); done
cargo run --release --quiet --manifest-path "$root/Cargo.toml" --example depth_sheet -- "$out" "${models[@]}" "${panos[@]}"
