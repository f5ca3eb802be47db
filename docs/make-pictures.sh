#!/usr/bin/env bash
# Remake the pictures of docs/ (needs Debian's chromium): the view and the plots of a
# `waldo demo` run, and the view of the browser test's made-up folder, which also has a
# virtual hand layer and robot contacts.
# And the view of an exploration (`waldo explore --session`), view-explore.png, and of
# a hand's program in a demo folder, view-hand-program.png.
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
demo="$tmp/waldo-demo"   # the page shows the folder's name
cargo run --quiet -- demo --out "$demo" >/dev/null
rm -rf docs/plots
WALDO_VIEW_DIR="$demo" WALDO_WRITE_DOCS=view cargo test --quiet -p waldo --test viewer_browser the_view_draws -- --nocapture
WALDO_WRITE_DOCS=view-layers cargo test --quiet -p waldo --test viewer_browser the_view_draws -- --nocapture
WALDO_WRITE_DOCS=1 cargo test --quiet -p waldo --test viewer_browser an_exploration_is_drawn -- --nocapture
WALDO_WRITE_DOCS=1 cargo test --quiet -p waldo --test viewer_browser a_demo_folder_draws -- --nocapture
