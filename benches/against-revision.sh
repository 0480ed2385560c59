#!/usr/bin/env bash
# Are the answers of this checkout those of an earlier revision? Builds REV in a temporary
# git worktree (or takes its binary from $OLD_BIN), runs every case in cases/, the hard-case
# list (as in tests/common/hard.rs) and the Newton baseline with both binaries, and compares
# each pair of output files with `vibrobed diff --tol TOL` (wall times left out).
#
#   benches/against-revision.sh REV [TOL]        e.g. benches/against-revision.sh 0ed70d0
#
# Prints one line per case and exits non-zero if any pair differs by more than TOL
# (default 1e-12) or if a run's outcome (its exit code) changed. Across a change of the
# file layout, pass what the layout added to `vibrobed diff` and the runs, e.g.
#   DIFF_ARGS="--ignore units --ignore long_name --ignore format --ignore case ..." \
#   RUN_ARGS="--set run.snapshots_per_decade=0" benches/against-revision.sh REV
set -euo pipefail
cd "$(dirname "$0")/.."
rev=${1:?usage: benches/against-revision.sh REV [TOL]}
tol=${2:-1e-12}
work=$(mktemp -d)
trap 'git worktree remove --force "$work/old" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT

cargo build --release --quiet
new=$PWD/target/release/vibrobed
if [ -n "${OLD_BIN:-}" ]; then
    old=$OLD_BIN
else
    git worktree add --quiet --detach "$work/old" "$rev"
    (cd "$work/old" && cargo build --release --quiet)
    old=$work/old/target/release/vibrobed
fi
mkdir -p "$work/a" "$work/b"

# name|--set overrides (the hard cases on their 12 x 24 grid with 3000 steps, no estimate)
hard="run.max_steps=3000 grid.nr=12 grid.nz=24 run.error_estimate=false"
runs=()
for c in cases/*.toml; do runs+=("$(basename "$c" .toml)|$c|"); done
while IFS='|' read -r name sets; do
    runs+=("hard-$name|cases/paper-vb1.14-uniform.toml|$hard $sets")
done <<'LIST'
dense|bed.particles=2800
weak-drive|drive.vb=0.6
dense-10x36|bed.particles=2800 grid.nr=10 grid.nz=36
strong-drive|drive.vb=4
e0.7|restitution.particle=0.7
e-eb0.7|restitution.particle=0.7 restitution.base=0.7
e-eb0.7-10x36|restitution.particle=0.7 restitution.base=0.7 grid.nr=10 grid.nz=36
ew0.2|restitution.wall=0.2
e1|restitution.particle=1
tall|bed.height=60
narrow|bed.radius=4
coarse|grid.nr=4 grid.nz=8
garzo-dufty-2100|model.closure=garzo-dufty bed.particles=2100
LIST
runs+=("garzo-dufty-vb1.14|cases/paper-vb1.14-uniform.toml|model.closure=garzo-dufty")

status=0
for entry in "${runs[@]}"; do
    IFS='|' read -r name case sets <<<"$entry"
    args=()
    for s in $sets; do args+=(--set "$s"); done
    set +e
    "$old" run "$case" "${args[@]}" -o "$work/a/$name.h5" --force --quiet >/dev/null 2>&1; ea=$?
    # shellcheck disable=SC2086
    "$new" run "$case" "${args[@]}" ${RUN_ARGS:-} -o "$work/b/$name.h5" --force --quiet >/dev/null 2>&1; eb=$?
    set -e
    if [ "$ea" = 2 ] && [ "$eb" != 2 ]; then
        # bad input to the old binary (e.g. a case with keys it does not know): nothing to
        # compare, and not a change of outcome
        echo "$name: the old binary rejects the case (exit 2); not compared"; continue
    fi
    if [ "$ea" != "$eb" ]; then
        echo "$name: exit code $ea before, $eb now"; status=1; continue
    fi
    if [ ! -f "$work/a/$name.h5" ] || [ ! -f "$work/b/$name.h5" ]; then
        if [ -f "$work/b/$name.h5" ]; then
            echo "$name: a file only from the new binary (exit $ea both)"
        elif [ -f "$work/a/$name.h5" ]; then
            echo "$name: a file only from the old binary (exit $ea both)"; status=1
        else
            echo "$name: no file either way (exit $ea)"
        fi
        continue
    fi
    # shellcheck disable=SC2086
    if line=$("$new" diff "$work/a/$name.h5" "$work/b/$name.h5" --tol "$tol" ${DIFF_ARGS:-} | tail -n 1); then
        echo "$name: $line"
    else
        echo "$name: $line"; status=1
    fi
done
# the Newton baseline on the Fig. 9 case
"$old" run cases/paper-vb1.14-uniform.toml --method newton --set run.error_estimate=false -o "$work/a/newton.h5" --force --quiet >/dev/null 2>&1 || true
# shellcheck disable=SC2086
"$new" run cases/paper-vb1.14-uniform.toml --method newton --set run.error_estimate=false ${RUN_ARGS:-} -o "$work/b/newton.h5" --force --quiet >/dev/null 2>&1 || true
# shellcheck disable=SC2086
if line=$("$new" diff "$work/a/newton.h5" "$work/b/newton.h5" --tol "$tol" ${DIFF_ARGS:-} | tail -n 1); then
    echo "newton: $line"
else
    echo "newton: $line"; status=1
fi
exit $status
