#!/bin/sh
# Tree / branch-and-bound time with and without sensing limits (spec §10),
# side by side: median of 5 runs of `uavtrack plan --solver tree --json
# --threads 1` per row (time_s = pre-computation + search). Usage, from
# the repository root: sh bench/sensing/measure.sh [path/to/uavtrack]
bin=${1:-target/release/uavtrack}
dir=bench/sensing
row() { # scenario horizon method
    for r in 1 2 3 4 5; do
        "$bin" plan --scenario "$dir/$1.toml" --horizon "$2" --solver tree \
            --tree-method "$3" --json --threads 1
    done | python3 "$dir/median.py" "$3"
}
echo "| scenario | H | method | leaves of the tree | expanded | leaves evaluated | median time (ms) | J | status |"
echo "|---|---|---|---|---|---|---|---|---|"
for s in paper paper_range paper_side; do row $s 7 enumerate; done
for h in 7 10; do for s in paper paper_range paper_side; do row $s $h bnb; done; done
for s in team team_range team_sector; do row $s 4 enumerate; done
for h in 5 7; do for s in team team_range team_sector; do row $s $h bnb; done; done
