#!/usr/bin/env bash
# Every comment or document that cites the design document names a section it
# has: a citation "docs/design.md §N[.M]" (or a chain of them: "§N, §M",
# "§N and §M", "§N-§M") must find the heading "N." or "N.M" in docs/design.md,
# a link "design.md#<anchor>" must find a heading with that anchor, nothing may
# cite "DESIGN §N", the specification that is not in the repository, and no
# source or build file may cite a bare "§N" without naming the document.
#
#   tools/check_design_citations.sh [ROOT]     (ROOT: the repository, by default this script's)
#
# Prints one line per bad citation (FILE:LINE: why) and exits 1; exits 0 with
# a one-line count when every citation holds; exits 2 when ROOT has no
# docs/design.md.
set -euo pipefail

root=${1:-"$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"}
design="$root/docs/design.md"
if [[ ! -f $design ]]; then
  echo "check_design_citations: $design: no such file" >&2
  exit 2
fi

# What is scanned: the sources, tests, tools, documentation and build files.
# Build trees and binary files (the archives of tests/data) are not.
paths=()
for p in src controller tools training tests bench fuzz firmware lab scripts sumo_net scenarios \
  docs cmake README.md CMakeLists.txt CMakePresets.json; do
  [[ -e "$root/$p" ]] && paths+=("$p")
done

# Section numbers of the headings ("## 4. The trajectory problems" -> 4,
# "### 4.2 The safety constraints" -> 4.2) and their anchors as GitHub makes
# them (lower case, punctuation dropped, spaces to hyphens).
declare -A section anchor
while IFS= read -r heading; do
  title=${heading#"${heading%%[! #]*}"}
  number=$(grep -oP '^[0-9]+(\.[0-9]+)*' <<<"$title" || true)
  [[ -n $number ]] && section[$number]=1
  slug=$(tr '[:upper:]' '[:lower:]' <<<"$title" | sed -E 's/[^a-z0-9 _-]//g; s/ /-/g')
  anchor[$slug]=1
done < <(grep -P '^#{1,6} ' "$design")

bad=0
citations=0
report() {
  echo "$1"
  bad=$((bad + 1))
}

# The old form.
while IFS= read -r hit; do
  report "${hit%:*}: cites ${hit##*:}, of a document that is not in the repository: cite docs/design.md"
done < <(cd "$root" && grep -rnIo --exclude-dir=build --exclude-dir='build-*' \
  'DESIGN §[0-9][0-9.]*' "${paths[@]}" || true)

# Every numbered citation, chains included.
number='§[0-9]+(\.[0-9]+)*'
while IFS= read -r hit; do
  where=${hit%:*}
  for n in $(grep -oP '§\K[0-9]+(\.[0-9]+)*' <<<"${hit##*:}"); do
    citations=$((citations + 1))
    [[ -n ${section[$n]+x} ]] || report "$where: cites docs/design.md §$n, which docs/design.md lacks"
  done
done < <(cd "$root" && grep -rnIoP --exclude-dir=build --exclude-dir='build-*' \
  "docs/design\.md $number((, | and |-)$number)*" "${paths[@]}" || true)

# Every link to a heading.
while IFS= read -r hit; do
  where=${hit%:*}
  a=${hit##*design.md#}
  citations=$((citations + 1))
  [[ -n ${anchor[$a]+x} ]] || report "$where: links to design.md#$a, which no heading of docs/design.md has"
done < <(cd "$root" && grep -rnIoP --exclude-dir=build --exclude-dir='build-*' \
  'design\.md#[A-Za-z0-9_-]+' "${paths[@]}" || true)

# A bare "§N" in a source, script or build file: which document? (Documents
# cite other manuals' sections too, so only these files are held to it.)
while IFS= read -r hit; do
  text=${hit#*:*:}
  where=${hit%":$text"}
  rest=$(sed -E "s/(docs\/design\.md|DESIGN) $number((, | and |-)$number)*//g" <<<"$text")
  if grep -qP '§ ?[0-9]' <<<"$rest"; then
    report "$where: cites §$(grep -oP '§ ?\K[0-9][0-9.]*' <<<"$rest" | head -1) without naming the document: cite docs/design.md §N"
  fi
done < <(cd "$root" && grep -rnIP --exclude-dir=build --exclude-dir='build-*' \
  --include='*.cpp' --include='*.hpp' --include='*.h' --include='*.cmake' \
  --include=CMakeLists.txt --include='*.sh' --include='*.py' '§ ?[0-9]' "${paths[@]}" || true)

if ((bad > 0)); then
  echo "check_design_citations: $bad bad citation(s)" >&2
  exit 1
fi
echo "check_design_citations: $citations citations of docs/design.md, each names a section it has"
