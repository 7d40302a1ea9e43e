#!/usr/bin/python3
"""The README's first screen as a newcomer runs it: the commands of its "A live session" block,
read from the README itself, each as written but for the build folder (--build) and the DDS
domain (--domain, so that the test meets no other server). The daemon serves the paper's car,
the dash runs in a real terminal (tmux), the heave breakdown is injected, and the dash shows
it; `susp status` shows it; `susp ftc on` switches the controller to the observer's estimate,
and the dash shows that too. Every wait is bounded and waits for what the screen or a command
says, never for a fixed time.

  test_readme_session.py --readme README.md --build BUILD_DIR --domain N
"""
import argparse
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time


def fail(message):
    print(f"test_readme_session: FAIL: {message}")
    sys.exit(1)


def session_lines(readme):
    text = open(readme, encoding="utf-8").read()
    m = re.search(r"## A live session\n.*?```sh\n(.*?)```", text, re.S)
    if not m:
        fail("README.md has no '## A live session' block of sh commands")
    lines = []
    for raw in m.group(1).splitlines():
        cmd = raw.split("#", 1)[0].strip() if not raw.strip().startswith("export") else raw.strip()
        if cmd:
            lines.append(cmd)
    return lines


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--readme", required=True)
    ap.add_argument("--build", required=True)
    ap.add_argument("--domain", required=True)
    a = ap.parse_args()
    root = os.path.dirname(os.path.abspath(a.readme))
    lines = session_lines(a.readme)
    env = dict(os.environ)
    programs = []
    for line in lines:
        if line.startswith("export "):
            # export CYCLONEDDS_URI=file://$PWD/...: with $PWD the clone, as the README says.
            name, _, value = line[len("export "):].split("#", 1)[0].strip().partition("=")
            env[name] = value.replace("$PWD", root)
            continue
        words = shlex.split(line)
        if not words[0].startswith("./build/"):
            fail(f"unexpected command in the README's session: {line}")
        words[0] = os.path.join(a.build, words[0][len("./build/"):])
        programs.append(words + ["--domain", a.domain])
    names = [os.path.basename(p[0]) + " " + (p[1] if len(p) > 1 else "") for p in programs]
    expected = ["suspd --until", "susp dash", "susp inject", "susp status", "susp ftc"]
    if [n[:len(e)] for n, e in zip(names, expected)] != expected or len(names) != len(expected):
        fail(f"the README's session changed: {names}; update this test with it")
    server, dash, inject, status, ftc = programs

    scratch = tempfile.mkdtemp(prefix="suspftc_readme_")
    tmux = ["tmux", "-L", f"readme{os.getpid()}"]
    log = open(os.path.join(scratch, "suspd.log"), "w")
    daemon = subprocess.Popen(server, cwd=root, env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        # Readiness: the server answers a status.
        deadline = time.monotonic() + 30
        while True:
            r = subprocess.run(status + ["--timeout", "2"], cwd=root, env=env, capture_output=True,
                               text=True, timeout=30)
            if r.returncode == 0:
                break
            if time.monotonic() > deadline or daemon.poll() is not None:
                fail(f"the server did not answer a status: {r.stderr}")
        dash_cmd = " ".join(shlex.quote(w) for w in dash)
        subprocess.run(tmux + ["new-session", "-d", "-s", "dash", "-x", "150", "-y", "50",
                               f"CYCLONEDDS_URI={shlex.quote(env['CYCLONEDDS_URI'])} {dash_cmd}"],
                       check=True, cwd=root, timeout=30)

        def screen_until(pred, what, timeout_s=30):
            end = time.monotonic() + timeout_s
            while True:
                s = subprocess.run(tmux + ["capture-pane", "-p", "-t", "dash"], capture_output=True,
                                   text=True, timeout=30).stdout
                if pred(s):
                    return s
                if time.monotonic() > end:
                    fail(f"the dash never showed {what}; last screen:\n{s}")
                time.sleep(0.1)  # a redraw comes 10 times a second: poll the screen, bounded

        screen_until(lambda s: "faults: none" in s, "the running car with no fault")
        r = subprocess.run(inject, cwd=root, env=env, capture_output=True, text=True, timeout=60)
        if r.returncode != 0 or "accepted:" not in r.stdout:
            fail(f"susp inject: exit {r.returncode}: {r.stdout}{r.stderr}")
        screen_until(lambda s: "faults: heave:breakdown" in s, "the heave breakdown")
        r = subprocess.run(status, cwd=root, env=env, capture_output=True, text=True, timeout=60)
        if r.returncode != 0 or "faults: heave:breakdown" not in r.stdout:
            fail(f"susp status does not show the fault: {r.stdout}{r.stderr}")
        r = subprocess.run(ftc, cwd=root, env=env, capture_output=True, text=True, timeout=60)
        if r.returncode != 0 or "accepted:" not in r.stdout:
            fail(f"susp ftc on: exit {r.returncode}: {r.stdout}{r.stderr}")
        screen_until(lambda s: "heave->observer" in s, "the supervisor's switch to the observer")
        print("test_readme_session: the README's live session works as written: "
              f"{len(programs)} commands, the fault and the switch seen on the dash")
    finally:
        subprocess.run(tmux + ["kill-server"], capture_output=True, timeout=30)
        daemon.terminate()
        try:
            daemon.wait(timeout=20)
        except subprocess.TimeoutExpired:
            daemon.kill()
        log.close()


if __name__ == "__main__":
    main()
