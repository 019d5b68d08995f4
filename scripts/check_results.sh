#!/usr/bin/env bash
# docs/RESULTS.md's generated tables against reproduce's.
#
#   scripts/check_results.sh             run a fresh full `reproduce` (about 2–3 min on 2 cores)
#                                        into a temporary folder and compare
#   scripts/check_results.sh DIR         compare with the RESULTS.md of an earlier run in DIR
#   scripts/check_results.sh --update [DIR]
#                                        write that run's tables into docs/RESULTS.md
#
# Every block of docs/RESULTS.md between `<!-- BEGIN GENERATED name -->` and
# `<!-- END GENERATED name -->` must equal the block of the same name in the RESULTS.md that
# `reproduce` renders from its results.json (latent_dmp_cli::report::results_md). Wall times
# are not in the blocks; every other number is deterministic for the seed (1, the default).
# Exit status 1 and a unified diff per differing block when they disagree.
set -euo pipefail
cd "$(dirname "$0")/.."

update=0
dir=""
for arg in "$@"; do
  case "$arg" in
    --update) update=1 ;;
    -h | --help) sed -n '2,15p' "$0"; exit 0 ;;
    *) dir="$arg" ;;
  esac
done
if [ -z "$dir" ]; then
  dir="$(mktemp -d)"
  trap 'rm -rf "$dir"' EXIT
  cargo run --release -q -p latent-dmp-cli -- reproduce --out "$dir"
fi
run="$dir/RESULTS.md"
doc="docs/RESULTS.md"
[ -f "$run" ] || { echo "$run: no RESULTS.md (run reproduce with this version first)" >&2; exit 2; }

block() { # FILE NAME: the lines between the block's markers
  awk -v b="<!-- BEGIN GENERATED $2 -->" -v e="<!-- END GENERATED $2 -->" \
    '$0 == e { f = 0 } f { print } $0 == b { f = 1 }' "$1"
}
names="$(grep -o '^<!-- BEGIN GENERATED [a-z0-9-]* -->$' "$run" | awk '{ print $4 }')"

if [ "$update" = 1 ]; then
  tmp="$(mktemp "$doc.XXXXXX")"
  awk 'FNR == NR {
         if ($0 ~ /^<!-- BEGIN GENERATED /) { n = $4; inb = 1; gen[n] = ""; next }
         if ($0 ~ /^<!-- END GENERATED /) { inb = 0; next }
         if (inb) gen[n] = gen[n] $0 "\n"
         next
       }
       /^<!-- BEGIN GENERATED / { print; n = $4; skip = (n in gen); if (skip) printf "%s", gen[n]; next }
       /^<!-- END GENERATED / { skip = 0; print; next }
       !skip { print }' "$run" "$doc" >"$tmp"
  mv "$tmp" "$doc"
  echo "updated the generated blocks of $doc from $run"
fi

status=0
for n in $names; do
  if ! grep -qx "<!-- BEGIN GENERATED $n -->" "$doc"; then
    echo "$doc: block $n missing" >&2
    status=1
    continue
  fi
  if ! diff -u --label "$doc ($n)" --label "reproduce ($n)" <(block "$doc" "$n") <(block "$run" "$n"); then
    status=1
  fi
done
if [ "$status" = 0 ]; then
  echo "$doc agrees with $run ($(echo $names | wc -w) generated blocks)"
fi
exit "$status"
