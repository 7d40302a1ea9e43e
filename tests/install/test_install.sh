#!/usr/bin/env bash
# The install as a user gets it (docs/install.md): `cmake --install --prefix` into a temporary
# root and `cpack -G DEB` unpacked with dpkg -x, then the installed programs run from there:
# --version, a 1 s fast scenario, `susp status` against a running installed suspd (with the
# installed settings and DDS configuration), `man -l` of a generated page, the bash
# completion, and `systemd-analyze verify` and `security` of the installed units.
# Usage: test_install.sh BUILD_DIR DOMAIN. Every step is bounded by `timeout`; the temporary
# root (about 20 MB) is removed at the end, also on failure.
set -euo pipefail
build=$(cd "$1" && pwd)
domain=$2
work=$(mktemp -d "$build/install-test.XXXXXX")
server_pid=""
cleanup() {
  if [[ -n $server_pid ]] && kill -0 "$server_pid" 2>/dev/null; then kill -KILL "$server_pid"; fi
  rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
step() { echo "--- $*"; }

step "cmake --install --prefix $work/prefix"
timeout 120 cmake --install "$build" --prefix "$work/prefix" >"$work/install.log" ||
  fail "cmake --install: $(tail -5 "$work/install.log")"
P=$work/prefix
for f in bin/suspd bin/susp bin/suspsim share/suspftc/campaign_plot.py \
  share/suspftc/scenarios/paper/passive.yaml share/doc/suspftc/index.md \
  share/doc/suspftc/suspd.md lib/systemd/system/suspd.service \
  "lib/systemd/system/suspd@.service" etc/suspftc/suspd.toml etc/suspftc/car1.toml \
  etc/suspftc/cyclonedds.xml share/man/man1/suspd.1 share/man/man1/susp.1 \
  share/man/man1/suspsim.1 share/bash-completion/completions/susp \
  share/bash-completion/completions/suspd share/bash-completion/completions/suspsim; do
  [[ -e $P/$f ]] || fail "not installed: $f"
done

step "--version"
for prog in suspd susp suspsim; do
  v=$(timeout 10 "$P/bin/$prog" --version) || fail "$prog --version exited $?"
  # The build's version (the version_flag test checks it against the build's header).
  [[ $v == "$prog "?* ]] || fail "$prog --version printed '$v', expected '$prog <version>'"
  [[ $v == "$prog $("$build/server/suspd" --version | cut -d' ' -f2)" ]] ||
    fail "$prog --version: '$v', not the build's version"
  echo "$v"
done

export CYCLONEDDS_URI=file://$P/etc/suspftc/cyclonedds.xml
step "a 1 s fast scenario from the install"
timeout 120 "$P/bin/suspd" --scenario "$P/share/suspftc/scenarios/paper/passive.yaml" --pace fast \
  --until 1 --record "$work/run.csv" --domain "$domain" --quiet >"$work/run.log" 2>&1 ||
  fail "suspd --until 1 exited $?: $(tail -5 "$work/run.log")"
last=$(tail -n 1 "$work/run.csv")
t_last=$(cut -d, -f2 <<<"$last")
python3 -c "import sys; t=float(sys.argv[1]); sys.exit(0 if abs(t - 1.0) < 1e-9 else 1)" "$t_last" ||
  fail "the record's last sample is at t = $t_last s, expected 1 s"
echo "recorded $(($(wc -l <"$work/run.csv") - 2)) samples, the last at t = $t_last s"

step "susp status against the installed suspd with the installed settings (car1.toml)"
"$P/bin/suspd" --config "$P/etc/suspftc/car1.toml" --domain "$domain" \
  >"$work/server.log" 2>&1 &
server_pid=$!
# susp status waits (up to --timeout) for the server's status: readiness, not a sleep.
status=$(timeout 60 "$P/bin/susp" status --domain "$domain" --vehicle car1 --timeout 30 --json) ||
  fail "susp status exited $?: $status $(tail -5 "$work/server.log")"
python3 -c "
import json, sys
s = json.loads(sys.argv[1])
assert s['vehicle'] == 'car1', s
print('status:', s['vehicle'], 'step', s['step'], 'pace', s['pace'])" "$status" ||
  fail "susp status --json: $status"
kill -TERM "$server_pid"
rc=0
timeout 20 tail --pid="$server_pid" -f /dev/null || fail "suspd did not stop within 20 s of SIGTERM"
wait "$server_pid" || rc=$?
server_pid=""
[[ $rc == 0 ]] || fail "suspd exited $rc on SIGTERM: $(tail -5 "$work/server.log")"

step "man -l"
page=$(MANWIDTH=100 timeout 30 man -l -P cat "$P/share/man/man1/susp.1" 2>&1) || fail "man -l susp.1: $page"
grep -q -- "--domain" <<<"$page" || fail "susp.1 does not document --domain"
grep -q "SEE ALSO" <<<"$page" || fail "susp.1 has no SEE ALSO"
grep -q "^SUBCOMMANDS" <<<"$page" || fail "susp.1 has no SUBCOMMANDS section"
grep -q -- "--sensor" <<<"$page" || fail "susp.1 does not document susp inject --sensor"
page=$(MANWIDTH=100 timeout 30 man -l -P cat "$P/share/man/man1/suspd.1" 2>&1) || fail "man -l suspd.1"
grep -q -- "--publish-rate" <<<"$page" || fail "suspd.1 does not document --publish-rate"

step "bash completion"
completions=$(PATH=$P/bin:$PATH bash -c '
  source "$1"
  COMP_WORDS=(susp sta); COMP_CWORD=1; _suspftc; echo "${COMPREPLY[*]}"
  COMP_WORDS=(susp inject --sen); COMP_CWORD=2; _suspftc; echo "${COMPREPLY[*]}"
  COMP_WORDS=(suspd --publish); COMP_CWORD=1; _suspftc; echo "${COMPREPLY[*]}"' _ \
  "$P/share/bash-completion/completions/susp")
echo "$completions"
[[ $(sed -n 1p <<<"$completions") == "status" ]] || fail "susp sta<TAB>: '$completions'"
[[ $(sed -n 2p <<<"$completions") == "--sensor" ]] || fail "susp inject --sen<TAB>: '$completions'"
[[ $(sed -n 3p <<<"$completions") == "--publish-rate" ]] || fail "suspd --publish<TAB>: '$completions'"

step "systemd-analyze verify and security of the installed units"
units=$work/units
mkdir -p "$units"
cp "$P/lib/systemd/system/suspd.service" "$units/"
# A template is verified as an instance of it.
cp "$P/lib/systemd/system/suspd@.service" "$units/suspd@car1.service"
for u in suspd.service suspd@car1.service; do
  # verify runs `man` for the units' Documentation=man:suspd(1): the installed page.
  out=$(MANPATH=$P/share/man: timeout 60 systemd-analyze verify "$units/$u" 2>&1) || fail "systemd-analyze verify $u: $out"
  # verify exits 0 on some problems it only reports: any line about the unit is one.
  if [[ -n ${out//[[:space:]]/} ]]; then fail "systemd-analyze verify $u: $out"; fi
  score=$(timeout 60 systemd-analyze security --offline=true "$units/$u" 2>&1 | tail -n 1)
  echo "$u: $score"
  python3 -c "
import re, sys
m = re.search(r'exposure level for \S+: ([0-9.]+)', sys.argv[1])
sys.exit(0 if m and float(m.group(1)) <= 3.0 else 1)" "$score" || fail "$u: $score (expected <= 3.0)"
done

step "cpack -G DEB, unpacked with dpkg -x"
(cd "$work" && timeout 300 cpack -G DEB --config "$build/CPackConfig.cmake" -B "$work/pkg" \
  >"$work/cpack.log" 2>&1) || fail "cpack: $(tail -5 "$work/cpack.log")"
deb=$(ls "$work"/pkg/suspftc_*.deb)
depends=$(dpkg-deb -f "$deb" Depends)
echo "$(basename "$deb"): Depends: $depends"
for lib in libddsc0debian libsundials libyaml-cpp libcivetweb; do
  grep -q "$lib" <<<"$depends" || fail "the package does not depend on $lib: $depends"
done
contents=$(dpkg-deb -c "$deb")
for f in ./usr/bin/suspd ./usr/bin/susp ./usr/bin/suspsim ./usr/lib/systemd/system/suspd.service \
  "./usr/lib/systemd/system/suspd@.service" ./etc/suspftc/car1.toml ./usr/share/man/man1/susp.1 \
  ./usr/share/bash-completion/completions/susp ./usr/share/doc/suspftc/index.md; do
  grep -q " $f\$" <<<"$contents" || fail "not in the package: $f"
done
conffiles=$(dpkg-deb -I "$deb" conffiles) || fail "the package has no conffiles"
grep -qx /etc/suspftc/car1.toml <<<"$conffiles" || fail "car1.toml is not a conffile: $conffiles"
# apt would install it: every dependency resolves (a simulation: nothing on the system changes).
sim=$(timeout 120 apt-get install -s "$deb" 2>&1) || fail "apt-get install -s: $sim"
grep -q "^Inst suspftc " <<<"$sim" || fail "apt-get install -s would not install it: $sim"
dpkg -x "$deb" "$work/root"
grep -q "^ExecStart=/usr/bin/suspd --config /etc/suspftc/%i.toml" \
  "$work/root/usr/lib/systemd/system/suspd@.service" || fail "suspd@.service in the package names other paths"
v=$(timeout 10 "$work/root/usr/bin/suspd" --version) || fail "the package's suspd --version"
echo "the package's $v"
echo "install test: ok"
