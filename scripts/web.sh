#!/usr/bin/env bash
# The crowd in a browser: builds examples/web_crowd.rs for wasm32-unknown-unknown (the `web`
# profile: release, optimized for size, link-time optimized; the `web` feature: the renderer on
# WebGL2), runs wasm-bindgen on it (the CLI of the same version as the wasm-bindgen in
# Cargo.lock, installed with `cargo install` when missing; the functions' names section left
# out: 40 % of a release module), shrinks it with wasm-opt where a recent one is installed
# (skipped otherwise), and lays out the page in target/web (or $WEB_OUT): index.html, pkg/ and
# the bundled sample under assets/.
#
#   bash scripts/web.sh            then   node scripts/web-test.mjs   (headless Chromium)
#   or serve target/web with any static server and open it.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${WEB_OUT:-target/web}"
target_dir="${CARGO_TARGET_DIR:-target}"
version=$(grep -A1 '^name = "wasm-bindgen"$' Cargo.lock | sed -n 's/^version = "\(.*\)"$/\1/p')
if [ "$(wasm-bindgen --version 2>/dev/null)" != "wasm-bindgen $version" ]; then
    cargo install wasm-bindgen-cli --version "$version"
fi
RUSTFLAGS="${RUSTFLAGS:-} --cfg getrandom_backend=\"wasm_js\"" \
    cargo build --profile web --example web_crowd --target wasm32-unknown-unknown --features web
rm -rf "$out"
mkdir -p "$out/assets/mocap"
wasm-bindgen --target web --no-typescript --remove-name-section --out-dir "$out/pkg" \
    "$target_dir/wasm32-unknown-unknown/web/examples/web_crowd.wasm"
wasm="$out/pkg/web_crowd_bg.wasm"
echo "web_crowd_bg.wasm as built: $(stat -c %s "$wasm") bytes"
# wasm-opt: $WASM_OPT, else the one on PATH, if newer than binaryen 108 (Debian 12's: its output
# has an externref table the browser rejects, tried); npm's `binaryen` package has a current
# one (`npm install --prefix DIR binaryen`, then WASM_OPT=DIR/node_modules/.bin/wasm-opt; 132
# tried).
wasm_opt="${WASM_OPT:-$(command -v wasm-opt || true)}"
binaryen=""
if [ -n "$wasm_opt" ]; then
    binaryen=$("$wasm_opt" --version | sed -n 's/^wasm-opt version \([0-9]*\).*/\1/p' || true)
fi
if [ -n "$binaryen" ] && [ "$binaryen" -gt 108 ]; then
    # The WebAssembly extensions Rust's wasm32 target uses by default.
    "$wasm_opt" -Oz --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext \
        --enable-mutable-globals --enable-reference-types --enable-multivalue \
        "$wasm" -o "$wasm.opt"
    mv "$wasm.opt" "$wasm"
    echo "web_crowd_bg.wasm after wasm-opt -Oz (binaryen $binaryen): $(stat -c %s "$wasm") bytes"
else
    echo "no wasm-opt newer than binaryen 108: the module is left as built"
fi
cp web/index.html "$out/"
cp -r assets/mocap/sample "$out/assets/mocap/"
echo "the page: $out/index.html (serve the folder: node scripts/web-test.mjs checks it)"
