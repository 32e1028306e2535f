#!/usr/bin/env bash
# Rays per second, phong against Intel Embree 3 in the same run, on the very same rays.
#
#     bench/embree/run.sh [bunny|dragon|all] [--rounds N] [--embree-config S]
#
# For each scene of the project's shared/bench folder: `raybench --export` writes the scene's
# triangles, its planes and its primary and shadow rays (one per pixel centre, 1920×1080, and
# one from each hit towards each light, with phong's offset), then N rounds (default 15)
# alternate one run of raybench and one of the Embree caster (caster.cpp, built here with
# g++; odd rounds phong first, even rounds Embree first), each tracing every kind of ray
# three times and keeping its best time, on 2 threads. The medians of the rounds are
# printed, with the median of each round's ratio (phong and Embree measured a few seconds
# apart, so that the machine's changes of speed fall on both), and the raw numbers go to
# target/bench/rays.tsv. (15 rounds, not 5 as until session 24: one round's ratio of the
# shadow rays ranged from 0.74 to 1.42 within one run.)
#
# `--embree-config S` hands Embree the device configuration S (`rtcNewDevice`): for
# instance `isa=avx2`, to compare phong's AVX2 code with Embree's AVX2 kernels on a CPU where
# Embree would pick its AVX-512 ones (the line Embree prints says which packets are native).
#
# Embree traces the scene as phong does (a plane becomes a square of two triangles, 2000 units
# a side) and, in a second run of the caster per round, the mesh alone: the ground's rays then
# cost Embree nothing, which favours Embree.
#
# Needs: libembree-dev and g++ (apt-get install libembree-dev g++), and ../shared beside the
# checkout.
set -euo pipefail
export LC_ALL=C

which_scenes=all
rounds=15
embree_config=()
while (($#)); do
    case "$1" in
    bunny | dragon | all) which_scenes=$1 ;;
    --rounds)
        rounds=${2:?--rounds needs a number}
        shift
        ;;
    --embree-config)
        embree_config=(--config "${2:?--embree-config needs a configuration string}")
        shift
        ;;
    *)
        echo "usage: bench/embree/run.sh [bunny|dragon|all] [--rounds N] [--embree-config S]" >&2
        exit 2
        ;;
    esac
    shift
done
if [[ $which_scenes == all ]]; then scenes=(bunny dragon); else scenes=("$which_scenes"); fi

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
shared=$root/../shared
if [[ ! -f $shared/bench/bunny.toml ]]; then
    echo "error: no benchmark scenes at $shared/bench (the project's shared folder must sit beside the checkout)" >&2
    exit 1
fi
shared=$(cd "$shared" && pwd)
if [[ ! -f /usr/include/embree3/rtcore.h ]] || ! command -v g++ >/dev/null; then
    echo "error: Embree 3 and g++ are needed: apt-get install libembree-dev g++" >&2
    exit 1
fi
target_dir=${CARGO_TARGET_DIR:-$root/target}
mkdir -p "$target_dir/bench"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

echo "== building raybench and the Embree caster"
(cd "$root" && cargo build --release --quiet -p phong --example raybench)
raybench=$target_dir/release/examples/raybench
caster=$target_dir/bench/embree-caster
g++ -O3 -march=native -std=c++17 -o "$caster" "$here/caster.cpp" -lembree3 -lpthread

# The M rays/s on the line of "$1" that starts with "$2".
rate() { grep "^$2" "$1" | grep -o '[0-9.]* M rays/s' | cut -d' ' -f1; }
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

tsv=$target_dir/bench/rays.tsv
printf 'scene\tround\tkind\tphong_bundles\tphong_single\tembree_packets\tembree_single\tembree_mesh_packets\tembree_mesh_single\n' >"$tsv"
for scene in "${scenes[@]}"; do
    # The scene with its mesh path made absolute, as the checkout's scripts do.
    sed -e "s#\"\.\./data/#\"$shared/data/#" "$shared/bench/$scene.toml" >"$scratch/$scene.toml"
    rays=$scratch/rays-$scene
    echo "== $scene: exporting the rays"
    "$raybench" "$scratch/$scene.toml" --repeat 1 --export "$rays" >/dev/null
    mkdir -p "$rays-mesh"
    for f in triangles.f32 primary.f32 shadow.f32 shadow_bundles.u32; do ln -s "$rays/$f" "$rays-mesh/$f"; done
    : >"$rays-mesh/planes.f32"
    for ((round = 1; round <= rounds; round++)); do
        # Odd rounds run phong first, even rounds Embree first, so that a change of the
        # machine's speed that follows a run's load does not always fall on the same one.
        if ((round % 2 == 1)); then
            "$raybench" "$scratch/$scene.toml" --repeat 3 >"$scratch/phong.txt"
            "$caster" "$rays" --repeat 3 "${embree_config[@]}" >"$scratch/embree.txt"
        else
            "$caster" "$rays" --repeat 3 "${embree_config[@]}" >"$scratch/embree.txt"
            "$raybench" "$scratch/$scene.toml" --repeat 3 >"$scratch/phong.txt"
        fi
        "$caster" "$rays-mesh" --repeat 3 "${embree_config[@]}" >"$scratch/embree-mesh.txt"
        for kind in primary shadow; do
            printf '%s\t%d\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$scene" "$round" "$kind" \
                "$(rate "$scratch/phong.txt" "$kind, bundles")" "$(rate "$scratch/phong.txt" "$kind: ")" \
                "$(rate "$scratch/embree.txt" "$kind, ")" "$(rate "$scratch/embree.txt" "$kind: ")" \
                "$(rate "$scratch/embree-mesh.txt" "$kind, ")" "$(rate "$scratch/embree-mesh.txt" "$kind: ")" >>"$tsv"
        done
        echo "   round $round of $rounds done"
    done
    head -1 "$scratch/embree.txt"
done

echo
echo "medians of $rounds rounds, M rays/s (2 threads; Embree packets: 4 × 4 primary, 16 shadow)"
echo "ratio: the median over the rounds of phong's bundles / Embree's packets in the same round"
printf '%-7s %-8s %14s %13s %15s %14s %8s %17s\n' scene kind "phong bundles" "phong single" \
    "Embree packets" "Embree single" ratio "Embree mesh only"
for scene in "${scenes[@]}"; do
    for kind in primary shadow; do
        column() { awk -F'\t' -v s="$scene" -v k="$kind" -v c="$1" '$1 == s && $3 == k { print $c }' "$tsv" | median; }
        ratio=$(awk -F'\t' -v s="$scene" -v k="$kind" '$1 == s && $3 == k { print $4 / $6 }' "$tsv" | median)
        printf '%-7s %-8s %14.1f %13.1f %15.1f %14.1f %7.2fx %10.1f / %.1f\n' "$scene" "$kind" \
            "$(column 4)" "$(column 5)" "$(column 6)" "$(column 7)" "$ratio" "$(column 8)" "$(column 9)"
    done
done
echo "(last column: Embree without the ground, packets / single rays; raw numbers in $tsv)"
