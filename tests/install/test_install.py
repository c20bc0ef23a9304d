#!/usr/bin/env python3
"""The installed and the packaged auvtune, run from outside the checkout (issue 18).

- prefix: `cmake --install BUILD --prefix TMP/prefix`;
- deb: `cpack -G DEB`, its Depends (every shared library the binary links has its Debian package
  listed, and the font), then `dpkg-deb -x` into a temporary folder: a relocated tree.

Either tree then: holds no build-tree marker and its binary no source path; `--version` is the
build's; `run` writes the build binary's CSV bytes and reads the tree's own config; `report`
writes the build binary's figures (the font found) and its snapshots (the mesh found); `serve`
answers /api/health and serves the dashboard's index.html. In prefix mode also the overrides:
the variables and flags, and a variable naming a missing folder (exit 2, naming it).

Usage: test_install.py prefix|deb BUILD_DIR SOURCE_DIR
"""
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "server"))
from auvtune_testlib import Checks, ServerProc  # noqa: E402

if len(sys.argv) != 4 or sys.argv[1] not in ("prefix", "deb"):
    print("usage: test_install.py prefix|deb BUILD_DIR SOURCE_DIR", file=sys.stderr)
    sys.exit(2)
MODE, BUILD, SOURCE = sys.argv[1], os.path.abspath(sys.argv[2]), os.path.abspath(sys.argv[3])
BUILD_BIN = os.path.join(BUILD, "auvtune")
for var in ("AUVTUNE_CONFIG_DIR", "AUVTUNE_WEB_DIR", "AUVTUNE_ASSETS_DIR", "AUVTUNE_DATA"):
    os.environ.pop(var, None)  # the lookup under test, not the caller's
check = Checks()


def run(binary, *args, cwd, env=None):
    return subprocess.run([binary, *args], capture_output=True, text=True, timeout=120, cwd=cwd,
                          env=None if env is None else {**os.environ, **env})


def read(path):
    with open(path, "rb") as f:
        return f.read()


def make_prefix(tmp):
    prefix = os.path.join(tmp, "prefix")
    r = subprocess.run(["cmake", "--install", BUILD, "--prefix", prefix], capture_output=True,
                       text=True, timeout=120)
    check("cmake --install", r.returncode == 0, r.stdout + r.stderr)
    return prefix


def dpkg_owner(path):
    r = subprocess.run(["dpkg", "-S", path], capture_output=True, text=True)
    return r.stdout.split(":")[0] if r.returncode == 0 else ""


def make_deb(tmp):
    r = subprocess.run(["cpack", "-G", "DEB", "-B", os.path.join(tmp, "pkg"), "--config",
                        os.path.join(BUILD, "CPackConfig.cmake")],
                       capture_output=True, text=True, timeout=120)
    debs = glob.glob(os.path.join(tmp, "pkg", "auvtune_*.deb"))
    check("cpack -G DEB builds auvtune_*.deb", r.returncode == 0 and len(debs) == 1,
          r.stdout + r.stderr)
    if not debs:
        return None
    info = subprocess.run(["dpkg-deb", "--info", debs[0]], capture_output=True, text=True).stdout
    depends_line = next((l.strip() for l in info.splitlines() if l.strip().startswith("Depends:")), "")
    print("# " + os.path.basename(debs[0]) + ": " + depends_line)
    depends = {d.split()[0] for d in depends_line[len("Depends:"):].split(",") if d.strip()}
    # Each library the binary itself links (NEEDED), to its file (ldd), to its package (dpkg -S).
    dyn = subprocess.run(["readelf", "-d", BUILD_BIN], capture_output=True, text=True).stdout
    needed = re.findall(r"\(NEEDED\)\s+Shared library: \[(.+?)\]", dyn)
    ldd = dict(re.findall(r"^\s*(\S+) => (\S+)", subprocess.run(
        ["ldd", BUILD_BIN], capture_output=True, text=True).stdout, re.M))
    for lib in needed:
        path = ldd.get(lib, lib)
        # dpkg knows a file by the path its package ships it at: /lib/... or /usr/lib/... on a
        # merged /usr, and a symlink's target only under that target's name.
        owner = next((o for o in (dpkg_owner(p) for p in (os.path.realpath(path), path)) if o), "")
        check(f"Depends lists {owner or '?'} for {lib}", owner in depends, depends_line)
    check("Depends lists fonts-dejavu-core (the report's font)", "fonts-dejavu-core" in depends,
          depends_line)
    root = os.path.join(tmp, "extracted")
    r = subprocess.run(["dpkg-deb", "-x", debs[0], root], capture_output=True, text=True)
    check("dpkg-deb -x", r.returncode == 0, r.stderr)
    return os.path.join(root, "usr")


def smoke(tree, tmp):
    """The tree's binary from a folder outside the checkout, against the build tree's."""
    binary = os.path.join(tree, "bin", "auvtune")
    work = os.path.join(tmp, "work")
    os.makedirs(work)
    check("the tree has its share/auvtune/{config,web,assets}",
          all(os.path.isdir(os.path.join(tree, "share", "auvtune", d)) for d in ("config", "web", "assets")))
    check("the tree holds no build-tree marker",
          not glob.glob(os.path.join(tree, "**", "auvtune_source_dir.txt"), recursive=True))
    check("the installed binary holds no source path", SOURCE.encode() not in read(binary))

    v, vb = run(binary, "--version", cwd=work), run(BUILD_BIN, "--version", cwd=work)
    check("--version prints the version and the commit, as the build's does",
          v.returncode == 0 and re.fullmatch(r"auvtune \d+\.\d+\.\d+ \(git \S+\)\n", v.stdout) is not None
          and v.stdout == vb.stdout, repr(v.stdout) + " vs " + repr(vb.stdout))

    paper = ["run", "--scenario", "paper-table4", "--controller", "pid", "--csv"]
    r, rb = run(binary, *paper, "out.csv", cwd=work), run(BUILD_BIN, *paper, "ref.csv", cwd=work)
    check("run paper-table4 pid from the tree", r.returncode == 0, r.stderr)
    check("... writes the build binary's CSV bytes", rb.returncode == 0 and
          read(os.path.join(work, "out.csv")) == read(os.path.join(work, "ref.csv")))
    # A scenario only the tree's config has: the tree reads its own, not the checkout's.
    scenarios = os.path.join(tree, "share", "auvtune", "config", "scenarios")
    shutil.copy(os.path.join(scenarios, "paper-table4.json"), os.path.join(scenarios, "tree-only.json"))
    r = run(binary, "run", "--scenario", "tree-only", "--controller", "pid", cwd=work)
    check("the tree's binary reads the tree's config folder", r.returncode == 0, r.stderr)

    rep = ["report", "--scenario", "paper-table4", "--controllers", "pid", "--out"]
    r, rb = run(binary, *rep, "report", cwd=work), run(BUILD_BIN, *rep, "ref-report", cwd=work)
    check("report from the tree", r.returncode == 0, r.stderr)
    figures = sorted(os.path.basename(p) for p in glob.glob(os.path.join(work, "ref-report", "fig*.png")))
    check("... writes the build binary's figures (font found)", rb.returncode == 0 and figures and all(
        read(os.path.join(work, "report", f)) == read(os.path.join(work, "ref-report", f))
        for f in figures), f"figures {figures}: {rb.stderr}")
    check("... and its snapshots (mesh found)",
          len(glob.glob(os.path.join(work, "report", "snapshot-pid-*.png"))) ==
          len(glob.glob(os.path.join(work, "ref-report", "snapshot-pid-*.png"))) > 0)

    server = ServerProc(binary, workdir=work)
    try:
        server.start()
        health = server.health()
        check("serve from the tree answers /api/health", health.get("status") == "ok", str(health))
        page = server.get("/")
        dist = os.path.join(SOURCE, "web", "dist", "index.html")
        if os.path.exists(dist):
            check("... and serves the dashboard's index.html",
                  page.status == 200 and page.body == read(dist), f"{page.status} {page.body[:200]!r}")
        else:
            print("# SKIP the dashboard check: web/dist is not built (scripts/setup_web.sh); "
                  "the placeholder page was installed")
            check("... and serves the placeholder's index.html", page.status == 200 and
                  page.body == read(os.path.join(SOURCE, "web", "placeholder", "index.html")))
    except Exception as e:  # noqa: BLE001: reported as a failed check with the server's stderr
        check("serve from the tree", False, f"{e}: {server.stderr_text()}")
    finally:
        server.stop()
        server.remove_dirs()
    return binary, work


def overrides(binary, work):
    """The variables and flags over the tree's folders, and a variable naming a missing folder."""
    missing = os.path.join(work, "missing")
    config = os.path.join(work, "my-config")
    shutil.copytree(os.path.join(SOURCE, "config"), config)
    os.remove(os.path.join(config, "scenarios", "tank-bump.json"))
    quick = ["run", "--scenario", "tank-bump", "--controller", "pid"]
    r = run(binary, *quick, cwd=work, env={"AUVTUNE_CONFIG_DIR": config})
    check("AUVTUNE_CONFIG_DIR is the config folder", r.returncode == 2 and "not found" in r.stderr, r.stderr)
    r = run(binary, *quick, "--config-dir", os.path.join(SOURCE, "config"), cwd=work,
            env={"AUVTUNE_CONFIG_DIR": missing})
    check("--config-dir wins over AUVTUNE_CONFIG_DIR", r.returncode == 0, r.stderr)
    for var, args in (("AUVTUNE_CONFIG_DIR", quick),
                      ("AUVTUNE_ASSETS_DIR", ["snapshot", "--out", os.path.join(work, "snap")]),
                      ("AUVTUNE_WEB_DIR", ["serve", "--port", "0", "--data", os.path.join(work, "d")])):
        r = run(binary, *args, cwd=work, env={var: missing})
        check(f"{var} naming a missing folder: exit 2, one line naming it", r.returncode == 2 and
              r.stderr == f"config error: {var} {missing} is not a folder; valid: an existing "
              "folder, or unset\n", f"exit {r.returncode}: {r.stderr!r}")
    r = run(binary, *quick, "--config-dir", missing, cwd=work)
    check("--config-dir naming a missing folder: exit 2, naming it",
          r.returncode == 2 and missing in r.stderr, r.stderr)
    r = run(binary, "serve", "--web", missing, "--port", "0", cwd=work)
    check("--web naming a missing folder: exit 2", r.returncode == 2 and "--web" in r.stderr, r.stderr)


with tempfile.TemporaryDirectory(prefix=f"auvtune-install-{MODE}-") as tmp:
    tree = make_prefix(tmp) if MODE == "prefix" else make_deb(tmp)
    if tree and os.path.exists(os.path.join(tree, "bin", "auvtune")):
        binary, work = smoke(tree, tmp)
        if MODE == "prefix":
            overrides(binary, work)
    else:
        check("the tree has bin/auvtune", False, str(tree))
check.exit()
