#!/bin/sh
# Regenerates the junction variants of this directory with `intman network
# junction` (docs/design.md §18.7): the family the general policy was trained
# on (train-*) and the junctions it never saw (unseen-*). Usage:
#   scenarios/junctions/make.sh [INTMAN]     (default: build/intman)
set -eu
here=$(dirname "$0")
intman=${1:-build/intman}
j() { name=$1; shift; "$intman" network junction "$@" --out "$here/$name" --quiet; }
j train-cross2        --roads 4 --straight-lanes 2 --turns none --approach-length 10
j train-tee-lr        --roads 3 --straight-lanes 1 --turns left,right
j train-cross-right   --roads 4 --straight-lanes 1 --turns right --approach-length 12
j train-cross2-left   --roads 4 --straight-lanes 2 --turns left --lane-width 0.8
j train-tee2          --roads 3 --straight-lanes 2 --turns none --approach-length 5 --exit-length 6
j unseen-cross-lr     --roads 4 --straight-lanes 1 --turns left,right --approach-length 9
j unseen-tee-left     --roads 3 --straight-lanes 1 --turns left --approach-length 8
j unseen-cross2-right --roads 4 --straight-lanes 2 --turns right --approach-length 6 --exit-length 8 --lane-width 0.75
j unseen-tee2-left    --roads 3 --straight-lanes 2 --turns left --approach-length 10
j unseen-cross3       --roads 4 --straight-lanes 3 --turns none
