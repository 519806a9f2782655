#!/usr/bin/env bash
# Cargo's runner for x86_64-pc-windows-gnu (.cargo/config.toml): runs a Windows program under
# Wine in the project's own prefix, which it creates on first use.
#   scripts/wine/run.sh PROGRAM.exe [ARGS…]
#   scripts/wine/run.sh --stop      stops the prefix's wineserver (scripts/test.sh, at the end)
# The prefix is $RAILVIB_WINEPREFIX, default <target dir>/wine-prefix; it gets the stand-in
# bcryptprimitives.dll (see bcryptprimitives.c) that Rust programs need under Debian's Wine 8.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
case "$target" in /*) ;; *) target="$root/$target" ;; esac
export WINEPREFIX="${RAILVIB_WINEPREFIX:-$target/wine-prefix}"
export WINEDEBUG="${WINEDEBUG:--all}"
# No Mono or Gecko installers: console programs need neither, and there is no network.
export WINEDLLOVERRIDES="${WINEDLLOVERRIDES:-mscoree,mshtml=}"
if [ "${1:-}" = "--stop" ]; then
  "${WINESERVER:-wineserver}" -k 2>/dev/null || true
  exit 0
fi
wine=$(command -v wine64 || command -v wine || true)
if [ -z "$wine" ] && [ -x /usr/lib/wine/wine64 ]; then wine=/usr/lib/wine/wine64; fi
[ -n "$wine" ] || { echo "scripts/wine/run.sh: wine64 not found (Debian: apt-get install wine64)" >&2; exit 127; }

stand_in="$WINEPREFIX/drive_c/windows/system32/bcryptprimitives.dll"
if [ ! -f "$stand_in" ]; then
  mkdir -p "$(dirname "$WINEPREFIX")"
  # One creator at a time (cargo may start several test programs).
  exec 9>"$WINEPREFIX.lock"
  flock 9
  if [ ! -f "$stand_in" ]; then
    echo "scripts/wine/run.sh: creating the Wine prefix $WINEPREFIX" >&2
    "$wine" wineboot --init >/dev/null 2>&1 || true
    "${WINESERVER:-wineserver}" -w 2>/dev/null || true
    dll="$WINEPREFIX/bcryptprimitives.dll"
    x86_64-w64-mingw32-gcc -shared -O2 -Wall -Wextra -Werror -o "$dll" "$here/bcryptprimitives.c" -ladvapi32
    mkdir -p "$(dirname "$stand_in")"
    cp "$dll" "$stand_in"
  fi
  exec 9>&-
fi
# One wineserver for the whole suite, lingering 60 s after its last client: otherwise each
# test program may meet the previous one's server as it exits (a race that fails the program
# at start-up with "wine client error: recvmsg: Connection reset by peer"). If a server is
# already running, this does nothing.
"${WINESERVER:-wineserver}" -p60 >/dev/null 2>&1 || true
exec "$wine" "$@"
