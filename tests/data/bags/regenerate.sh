#!/bin/sh
# Regenerate the committed input bags and their expectations from the scenario files.
#
#   sh tests/data/bags/regenerate.sh            (from the repository root)
#
# Each scenarios/NAME.toml becomes the bag directory NAME/ (metadata.yaml v9 + NAME_0.mcap) and
# expected/NAME.json: for each command, what a replay under default node parameters must give,
# from the batch runner Case::run() on the same inputs (`nosecap bag make --expect`). The
# Humble-era bag humble_run0464_afterbody/ (metadata.yaml v5 + a sqlite3 .db3 with Humble's
# schema) comes from the afterbody scenario.
set -e
cd "$(dirname "$0")"
if [ -z "$NOSECAP" ]; then
  (cd ../../.. && cargo build --quiet --bin nosecap)
  NOSECAP="$(cd ../../.. && pwd)/target/debug/nosecap"
fi
for s in run0464_sled run0464_afterbody clearing contact several; do
  rm -rf "$s"
  "$NOSECAP" bag make "scenarios/$s.toml" -o "$s" --expect "expected/$s.json"
done
rm -rf humble_run0464_afterbody
"$NOSECAP" bag make scenarios/run0464_afterbody.toml -o humble_run0464_afterbody --storage sqlite3 \
  --expect expected/humble_run0464_afterbody.json
