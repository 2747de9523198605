#!/usr/bin/env bash
# The N longest functions of the project's C++ sources (lambdas apart), as
# "LINES FILE:LINE NAME", longest first. Lines run from the line where the
# function starts to its closing brace (Universal Ctags' line and end fields).
# Usage: tools/longest_functions.sh [N] [SOURCE_ROOT]   (default 8 and the repository)
set -euo pipefail
n=${1:-8}
root=${2:-$(cd "$(dirname "$0")/.." && pwd)}
command -v ctags > /dev/null || { echo "longest_functions: needs Universal Ctags (ctags)" >&2; exit 2; }
cd "$root"
dirs=()
for d in src controller tools training bench fuzz; do [ -d "$d" ] && dirs+=("$d"); done
find "${dirs[@]}" -name '*.cpp' -o -name '*.hpp' | sort |
  ctags -L - --languages=C++ --kinds-C++=f --fields=+ne -o - |
  awk -F'\t' '$1 !~ /^__anon/ {
      line = ""; end = ""; scope = ""
      for (i = 4; i <= NF; i++) {
        if ($i ~ /^line:/) line = substr($i, 6)
        else if ($i ~ /^end:/) end = substr($i, 5)
        else if ($i ~ /^(namespace|class|struct):/) { scope = $i; sub(/^[a-z]+:/, "", scope) }
      }
      if (line != "" && end != "") {
        name = $1; if (scope != "" && scope !~ /__anon/) name = scope "::" $1
        sub(/^intman::/, "", name)
        print end - line + 1, $2 ":" line, name
      }
    }' | sort -k1,1nr -k2,2 | head -n "$n"
