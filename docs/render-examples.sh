#!/usr/bin/env bash
# Regenerates every image under docs/ from the scene files, with the release binary:
#   bash docs/render-examples.sh
# Each example renders at its own [render] settings (640×360, 4 samples); the examples whose
# idea is a comparison also render a second time with one setting changed.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo build --release --locked -p phong-cli
phong=target/release/phong

# The built-in scene of `phong render` (no scene file), as the README shows it.
"$phong" render -q -o docs/builtin.png

for scene in examples/*.toml; do
    name=$(basename "$scene" .toml)
    "$phong" render -q "$scene" -o "docs/$name.png"
done

# The comparisons: the same scene with one render setting changed.
"$phong" render -q examples/phong-vs-blinn.toml --model blinn-phong -o docs/phong-vs-blinn-blinn.png
"$phong" render -q examples/far-viewer.toml --viewer infinite -o docs/far-viewer-infinite.png

# The encoding has no command-line flag: render a copy of the scene with encoding = "linear".
# The copy sits beside the original so that any relative path in it would still resolve.
linear_copy=examples/.srgb-encoding-linear.toml.tmp
trap 'rm -f "$linear_copy"' EXIT
sed 's/^encoding = "srgb"/encoding = "linear"/' examples/srgb-encoding.toml >"$linear_copy"
"$phong" render -q "$linear_copy" -o docs/srgb-encoding-linear.png

ls -l docs/*.png
