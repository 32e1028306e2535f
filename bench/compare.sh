#!/usr/bin/env bash
# Times phong against POV-Ray 3.7 on the benchmark scenes of the project's shared/bench folder.
#
#     bench/compare.sh [spheres|bunny|dragon|all] [--runs N] [--no-warmup]
#
# Both renderers run whole process to whole process (parse the scene, render 1920×1080 at one
# sample per pixel, write the PNG), on 2 threads each, as shared/bench/README.md prescribes for
# POV-Ray. The two are interleaved, one run of each per round, so that a change in the machine's
# load during the run falls on both alike. One untimed run of each comes first: it warms the page
# cache and tells whether phong supports the scene at all.
#
# Each timed run comes right after an untimed run of the same command (hyperfine's --warmup 1),
# for both renderers alike. On this project's machines (virtual machines), a process that
# follows one which freed much memory pays for first touching its own memory again: phong's
# system time on "dragon" goes from 0.05-0.08 s to 0.6-0.85 s right after a POV-Ray run (or
# after any process that touched and freed 3 GB), most of it in the kernel zeroing pages. The
# warm-up run makes each timed run start from the state that the program itself leaves behind,
# which is what a user running it twice sees. --no-warmup times each run cold, as before.
#
# Timing is done by hyperfine when it is installed (one `--runs 1` call per run, read back from
# its --export-json), else by bash's own clock ($EPOCHREALTIME). Raw times go to
# target/bench/times.tsv; POV-Ray's mesh include files are made once into target/pov/.
#
# Environment: PYTHON (default python3) runs shared/bench/pov_mesh.py, which needs NumPy;
# TIMER=bash uses bash's clock even where hyperfine is installed.
set -euo pipefail
export LC_ALL=C # $EPOCHREALTIME and awk must agree on the decimal point

usage() {
    echo "usage: bench/compare.sh [spheres|bunny|dragon|all] [--runs N] [--no-warmup]" >&2
    exit 2
}

# --- Arguments ---------------------------------------------------------------------------
which_scenes=all
runs=5
warmup=yes
while (($#)); do
    case "$1" in
    spheres | bunny | dragon | all) which_scenes=$1 ;;
    --runs)
        (($# >= 2)) || usage
        runs=$2
        shift
        ;;
    --runs=*) runs=${1#--runs=} ;;
    --no-warmup) warmup=no ;;
    -h | --help) usage ;;
    *)
        echo "error: unknown argument '$1'" >&2
        usage
        ;;
    esac
    shift
done
if ! [[ $runs =~ ^[1-9][0-9]*$ ]]; then
    echo "error: --runs needs a positive whole number, not '$runs'" >&2
    exit 2
fi
if [[ $which_scenes == all ]]; then
    scenes=(spheres bunny dragon)
else
    scenes=("$which_scenes")
fi

# --- Where things are --------------------------------------------------------------------
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bench_dir=$root/../shared/bench
if [[ ! -f $bench_dir/spheres.pov ]]; then
    cat >&2 <<EOF
error: no benchmark scenes at $bench_dir
The scenes (SCENE.toml for phong, SCENE.pov for POV-Ray, pov_mesh.py) come from the project's
shared/bench folder, which must sit beside the checkout: $(dirname "$root")/shared/bench,
with the meshes in $(dirname "$root")/shared/data/meshes.
EOF
    exit 1
fi
bench_dir=$(cd "$bench_dir" && pwd)
mesh_dir=$(cd "$bench_dir/.." && pwd)/data/meshes
target_dir=${CARGO_TARGET_DIR:-$root/target}
pov_cache=$target_dir/pov
results_dir=$target_dir/bench
mkdir -p "$pov_cache" "$results_dir"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
times_file=$results_dir/times.tsv
printf 'scene\trenderer\trun\twall_s\tcpu_s\n' >"$times_file"

# --- Tools -------------------------------------------------------------------------------
if ! command -v povray >/dev/null; then
    echo "error: povray is not installed; install it with: apt-get install povray" >&2
    exit 1
fi
if [[ ${TIMER:-} == bash ]]; then
    timer=bash
elif command -v hyperfine >/dev/null; then
    timer=hyperfine
else
    timer=bash
    echo "note: hyperfine is not installed (apt-get install hyperfine); timing with bash's clock" >&2
fi
python=${PYTHON:-python3}

echo "== building phong (release)"
(cd "$root" && cargo build --release --quiet -p phong-cli --bin phong)
phong=$target_dir/release/phong

# --- Helpers -----------------------------------------------------------------------------

# The seconds one run of the command "$@" takes, whole process, on stdout as "WALL CPU" (CPU =
# user + system, which the machine's other load inflates less than the wall-clock time). Its
# own output goes to $scratch/log; a failing run stops the script, as the untimed probe run of
# the same command succeeded.
time_once() {
    local wall cpu
    if [[ $timer == hyperfine ]]; then
        local quoted="" word
        for word in "$@"; do
            quoted+="'${word//\'/\'\\\'\'}' "
        done
        local warmups=0
        [[ $warmup == yes ]] && warmups=1
        hyperfine --shell=none --warmup "$warmups" --runs 1 --style basic \
            --export-json "$scratch/run.json" "$quoted" >>"$scratch/log" 2>&1 || {
            echo "error: this run failed under hyperfine: $*" >&2
            exit 1
        }
        json_number() { grep -o "\"$1\": *[0-9.eE+-]*" "$scratch/run.json" | grep -o '[0-9.eE+-]*$'; }
        wall=$(awk -v s="$(json_number median)" 'BEGIN { printf "%.6f", s }')
        cpu=$(awk -v u="$(json_number user)" -v s="$(json_number system)" \
            'BEGIN { printf "%.6f", u + s }')
    else
        # `times` prints the children's user and system time (as 1m2.345s) on its second
        # line. It must run in this shell, not in a pipe or $(...): a forked shell has no
        # children's time yet.
        children_cpu() {
            awk 'NR == 2 {
                for (i = 1; i <= 2; i++) { split($i, t, /[ms]/); sum += 60 * t[1] + t[2] }
                printf "%.6f", sum }' "$1"
        }
        local start end
        if [[ $warmup == yes ]]; then
            "$@" >>"$scratch/log" 2>&1 || {
                echo "error: this run failed: $*" >&2
                exit 1
            }
        fi
        times >"$scratch/times.before"
        start=$EPOCHREALTIME
        "$@" >>"$scratch/log" 2>&1 || {
            echo "error: this run failed: $*" >&2
            exit 1
        }
        end=$EPOCHREALTIME
        times >"$scratch/times.after"
        wall=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.6f", b - a }')
        cpu=$(awk -v a="$(children_cpu "$scratch/times.before")" \
            -v b="$(children_cpu "$scratch/times.after")" 'BEGIN { printf "%.6f", b - a }')
    fi
    echo "$wall $cpu"
}

# "median min max" of column $1 of the lines on stdin.
summarise() {
    awk -v c="$1" '{ print $c }' | sort -g | awk '{ v[NR] = $1 }
        END {
            m = (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2
            printf "%.3f %.3f %.3f\n", m, v[1], v[NR]
        }'
}

# Makes POV-Ray's mesh2 include for a mesh scene into $pov_cache, once (again only when the
# OBJ or the converter is newer). Arguments as shared/bench/README.md gives them to pov_mesh.py.
make_pov_mesh() {
    local obj=$mesh_dir/$1 scale=$2 tx=$3 ty=$4 tz=$5 name=$6 out=$pov_cache/$7
    if [[ -f $out && $out -nt $obj && $out -nt $bench_dir/pov_mesh.py ]]; then
        return 0
    fi
    if ! "$python" -c 'import numpy' 2>/dev/null; then
        echo "  POV-Ray: pov_mesh.py needs NumPy for $python: apt-get install python3-numpy" \
            "(or pip install numpy, or PYTHON=/path/to/a/python/with/numpy)" >&2
        return 1
    fi
    echo "  making $out (once)"
    "$python" "$bench_dir/pov_mesh.py" "$obj" "$scale" "$tx" "$ty" "$tz" "$name" "$out.tmp"
    mv "$out.tmp" "$out"
}

# --- The runs ----------------------------------------------------------------------------
echo "== machine: $(nproc) cores, load before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "== phong $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo '(no git)')," \
    "$("$phong" --version 2>/dev/null | head -n1); $(povray --version 2>&1 | grep -m1 '^POV-Ray');" \
    "timer: $timer; $runs timed runs each, warm-up before each: $warmup"

rows=()
for scene in "${scenes[@]}"; do
    echo "== $scene"
    pov_ok=yes
    case "$scene" in
    bunny) make_pov_mesh stanford-bunny.obj 10 0.1684 -0.3298 0.0154 \
        M_stanford_bunny stanford_bunny.inc || pov_ok=no ;;
    dragon) make_pov_mesh stanford-dragon.obj 20 0.1176 -1.0545 0.0921 \
        M_stanford_dragon stanford_dragon.inc || pov_ok=no ;;
    esac

    phong_cmd=("$phong" render "$bench_dir/$scene.toml" -o "$scratch/phong_$scene.png"
        --threads 2 --quiet)
    pov_cmd=(povray "+I$bench_dir/$scene.pov" "+O$scratch/pov_$scene.png" +W1920 +H1080
        -A +WT2 -D -V -GA File_Gamma=1.0 "+L$pov_cache")

    # The untimed probe runs: does each renderer take the scene at all?
    phong_ok=yes
    phong_rc=0
    "${phong_cmd[@]}" >"$scratch/probe.log" 2>&1 || phong_rc=$?
    if ((phong_rc != 0)); then
        phong_ok=no
        echo "  phong: not supported yet (exit code $phong_rc: $(grep -m1 . "$scratch/probe.log"))"
    fi
    if [[ $pov_ok == yes ]] && ! { "${pov_cmd[@]}" >"$scratch/probe.log" 2>&1 &&
        [[ -s $scratch/pov_$scene.png ]]; }; then
        pov_ok=no
        echo "  POV-Ray failed on $scene.pov:" >&2
        tail -n 5 "$scratch/probe.log" >&2
    fi

    : >"$scratch/phong.times"
    : >"$scratch/pov.times"
    for ((run = 1; run <= runs; run++)); do
        if [[ $phong_ok == yes ]]; then
            t=$(time_once "${phong_cmd[@]}")
            echo "$t" >>"$scratch/phong.times"
            printf '%s\tphong\t%d\t%s\t%s\n' "$scene" "$run" $t >>"$times_file"
        fi
        if [[ $pov_ok == yes ]]; then
            t=$(time_once "${pov_cmd[@]}")
            echo "$t" >>"$scratch/pov.times"
            printf '%s\tpovray\t%d\t%s\t%s\n' "$scene" "$run" $t >>"$times_file"
        fi
        line="  round $run/$runs:"
        [[ $phong_ok == yes ]] &&
            line+=" phong $(awk 'END { print $1 " s (CPU " $2 " s)" }' "$scratch/phong.times")"
        [[ $pov_ok == yes ]] &&
            line+=" POV-Ray $(awk 'END { print $1 " s (CPU " $2 " s)" }' "$scratch/pov.times")"
        echo "$line"
    done

    phong_med=- phong_range=- pov_med=- pov_range=- ratio=- round_ratio=- phong_cpu=- pov_cpu=-
    if [[ $phong_ok == yes ]]; then
        read -r phong_med lo hi < <(summarise 1 <"$scratch/phong.times")
        read -r phong_cpu _ _ < <(summarise 2 <"$scratch/phong.times")
        phong_range="$lo .. $hi"
    else
        phong_med="phong: not supported yet"
    fi
    if [[ $pov_ok == yes ]]; then
        read -r pov_med lo hi < <(summarise 1 <"$scratch/pov.times")
        read -r pov_cpu _ _ < <(summarise 2 <"$scratch/pov.times")
        pov_range="$lo .. $hi"
    else
        pov_med="POV-Ray: not run"
    fi
    if [[ $phong_ok == yes && $pov_ok == yes ]]; then
        ratio=$(awk -v p="$phong_med" -v q="$pov_med" 'BEGIN { printf "%.2fx", q / p }')
        # Each round's two runs are seconds apart, so a change in the machine's speed falls
        # on both: the median of the rounds' own ratios.
        round_ratio=$(paste "$scratch/phong.times" "$scratch/pov.times" |
            awk '{ print $3 / $1 }' | sort -g |
            awk '{ r[NR] = $1 } END { printf "%.2fx", NR % 2 ? r[(NR + 1) / 2] : (r[NR / 2] + r[NR / 2 + 1]) / 2 }')
    fi
    rows+=("$scene|$phong_med|$pov_med|$ratio|$round_ratio|$phong_range|$pov_range|$phong_cpu|$pov_cpu")
done

# --- The table ---------------------------------------------------------------------------
echo "== load after: $(cut -d' ' -f1-3 /proc/loadavg); raw times in $times_file"
echo
# The ratio of the medians of the wall-clock times, and the median of the rounds' own ratios
# (the two runs of a round are seconds apart, while this machine's speed moves by up to 1.7x
# between minutes); the CPU columns are medians of user + system.
# Plain ASCII, so that awk's byte-counted widths line up on any machine.
{
    echo "scene|phong median (s)|POV-Ray median (s)|ratio POV-Ray/phong|median of rounds' ratios|phong min .. max (s)|POV-Ray min .. max (s)|phong CPU (s)|POV-Ray CPU (s)"
    printf '%s\n' "${rows[@]}"
} | awk -F'|' '{
    for (i = 1; i <= NF; i++) { cell[NR, i] = $i; if (length($i) > w[i]) w[i] = length($i) }
    if (NF > cols) cols = NF
}
END {
    for (r = 1; r <= NR; r++) {
        line = ""
        for (i = 1; i <= cols; i++) line = line sprintf("%-" w[i] + 2 "s", cell[r, i])
        sub(/ +$/, "", line)
        print line
    }
}'
