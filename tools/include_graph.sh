#!/usr/bin/env bash
# The dependencies between the folders of src/ (one static library each), as
# arrows "from -> to": what each folder's files #include from the others, and
# (--cmake) what each folder library links in CMakeLists.txt. Exits 1, naming
# them, when the arrows hold a cycle, or an arrow that --forbid lists.
# Usage: tools/include_graph.sh [--cmake] [--forbid FROM:TO[,TO...]]... [ROOT]
#   ROOT: the source tree (default: the one this script is in)
set -euo pipefail
mode=include
forbid=()
while [ $# -gt 0 ]; do
  case $1 in
    --cmake) mode=cmake; shift ;;
    --forbid) forbid+=("${2:?--forbid FROM:TO[,TO...]}"); shift 2 ;;
    -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
    -*) echo "include_graph.sh: unknown option $1" >&2; exit 2 ;;
    *) break ;;
  esac
done
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
[ -d "$root/src" ] || { echo "include_graph.sh: $root has no src/" >&2; exit 2; }
folders=$(cd "$root/src" && for d in */; do echo "${d%/}"; done)
is_folder() { grep -qx "$1" <<<"$folders"; }

arrows() {
  if [ "$mode" = include ]; then
    for from in $folders; do
      # #include "folder/file.hpp" lines only; a folder's own files are no arrow.
      grep -ho '^#include "[a-z_]*/' "$root/src/$from"/* 2>/dev/null |
        sed 's/^#include "//; s,/$,,' | sort -u | while read -r to; do
          if [ "$to" != "$from" ] && is_folder "$to"; then echo "$from -> $to"; fi
        done
    done
  else
    # target_link_libraries(intman_FOLDER ... intman_OTHER ...), over several lines.
    awk '/target_link_libraries\(intman_[a-z_]+/ { on = 1; text = "" }
         on { text = text " " $0 }
         on && /\)/ { on = 0; n = split(text, w, /[ ()\t]+/); from = ""
           for (i = 1; i <= n; i++) if (w[i] ~ /^intman_/) {
             if (from == "") from = substr(w[i], 8); else print from " -> " substr(w[i], 8) } }' \
      "$root/CMakeLists.txt" | while read -r from _ to; do
        if is_folder "$from" && is_folder "$to"; then echo "$from -> $to"; fi
      done
  fi
}

graph=$(arrows | sort -u)
echo "$graph"
status=0
# tsort reports a loop on stderr when the arrows hold one.
if ! loops=$(awk '{ print $1, $3 }' <<<"$graph" | tsort 2>&1 >/dev/null) || [ -n "$loops" ]; then
  echo "include_graph.sh: a cycle between folders:" >&2
  echo "$loops" | sed -n 's/^tsort: //p' >&2
  status=1
fi
for rule in "${forbid[@]}"; do
  from=${rule%%:*}
  IFS=, read -ra tos <<<"${rule#*:}"
  for to in "${tos[@]}"; do
    if grep -qx "$from -> $to" <<<"$graph"; then
      echo "include_graph.sh: forbidden arrow $from -> $to" >&2
      status=1
    fi
  done
done
exit $status
