"""`granvib sweep SWEEP.toml`: any scene keys over lists, cartesian or zipped, run in parallel on
the local cores, resumable, plus a Snakefile and a points list for a workflow engine or a batch
system (doc/granvib-command.md).

Sweep file (paths relative to the sweep file, except `out`, relative to the current folder):

    [sweep]
    name   = "beta_vs_vb"
    scene  = "../scenes/headline.toml"
    engine = "hard"              # hard | soft
    mode   = "cartesian"         # cartesian | zip
    out    = "runs/paper/beta_vs_vb"   # default runs/sweeps/<name>
    np     = 1                   # MPI ranks per soft point
    jobs   = 0                   # parallel points, 0 = cores / np
    [set]                        # fixed overrides for every point
    "run.average" = 200.0
    [vary]                       # key = list (or nested: [vary.system] particles = [...])
    "system.particles" = [700, 1400]
    "base.frequency"   = [0.565, 1.13]
    [figure]                     # optional: what to draw from the points
    kind   = "beta"              # beta | profiles | maps
    x      = "v_b"               # a varied key, or v_b (= 4 A nu)
    series = "system.particles"
    file   = "figures/beta_vs_vb.png"
    data   = "data/beta_vs_vb.csv"

Each point is `granvib run SCENE --engine E --set k=v ... --out OUT/<point>.partial`, renamed to
OUT/<point> when it finished (a point is done when OUT/<point>/summary.json exists; done points
are never run again; a stale .partial folder is removed and the point rerun).
"""
from __future__ import annotations

import csv
import itertools
import json
import math
import os
import shlex
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

from . import die_with_parent
from . import results as res
from . import scene as sc


class SweepError(ValueError):
    pass


import signal  # noqa: E402
import threading  # noqa: E402

_ACTIVE: set = set()          # running point processes (each the leader of its own session)
_LOCK = threading.Lock()


def stop_points(sig=signal.SIGTERM) -> None:
    """Send sig to every running point's process group (granvib run and its engine)."""
    with _LOCK:
        procs = list(_ACTIVE)
    for proc in procs:
        try:
            os.killpg(proc.pid, sig)
        except (ProcessLookupError, PermissionError):
            pass
    for proc in procs:
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


SWEEP_KEYS = {"name", "scene", "engine", "mode", "out", "np", "jobs", "description", "seeds"}
FIGURE_KEYS = {"kind", "x", "series", "file", "data", "xlabel", "title", "xscale", "select",
               "zmax"}


def load(path, extra_set=(), vary_override=()) -> dict:
    path = Path(path)
    raw = sc.read_toml(path, "sweep", SweepError)
    for sec in raw:
        if sec not in ("sweep", "set", "vary", "figure"):
            raise SweepError(f"{path}: unknown section [{sec}] (sweep, set, vary, figure)")
    sw = raw.get("sweep", {})
    for k in sw:
        if k not in SWEEP_KEYS:
            raise SweepError(f"{path}: unknown key sweep.{k} (known: {', '.join(sorted(SWEEP_KEYS))})")
    fig = raw.get("figure", {})
    for k in fig:
        if k not in FIGURE_KEYS:
            raise SweepError(f"{path}: unknown key figure.{k} "
                             f"(known: {', '.join(sorted(FIGURE_KEYS))})")
    if "scene" not in sw:
        raise SweepError(f"{path}: sweep.scene is required")
    name = sw.get("name", path.stem)
    engine = sw.get("engine", "hard")
    if engine not in ("hard", "soft"):
        raise SweepError(f"{path}: sweep.engine = {engine!r}: must be hard or soft")
    mode = sw.get("mode", "cartesian")
    if mode not in ("cartesian", "zip"):
        raise SweepError(f"{path}: sweep.mode = {mode!r}: must be cartesian or zip")
    fixed = sc.flatten(raw.get("set", {}))
    for t in extra_set:
        s_, k_, v_ = sc.parse_override(t)
        fixed[f"{s_}.{k_}"] = v_
    vary = sc.flatten(raw.get("vary", {}))
    for t in vary_override:
        if "=" not in t:
            raise SweepError(f"--vary {t!r}: expected section.key=v1,v2,...")
        k_, vals = t.split("=", 1)
        vary[k_.strip()] = [sc.parse_override(f"{k_.strip()}={v}")[2] for v in vals.split(",")]
    for k, v in vary.items():
        if not isinstance(v, list) or not v:
            raise SweepError(f"{path}: vary.{k} = {v!r}: expected a non-empty list")
        if k.count(".") != 1:
            raise SweepError(f"{path}: vary.{k}: key must be section.key")
    if mode == "zip" and len({len(v) for v in vary.values()}) > 1:
        raise SweepError(f"{path}: mode zip needs lists of equal length: "
                         + ", ".join(f"{k} ({len(v)})" for k, v in vary.items()))
    scene_path = (path.parent / sw["scene"]).resolve()
    out = Path(sw.get("out", f"runs/sweeps/{name}"))
    return {"path": path.resolve(), "name": name, "scene": scene_path, "engine": engine,
            "mode": mode, "out": out, "np": int(sw.get("np", 1)), "jobs": int(sw.get("jobs", 0)),
            "seeds": int(sw.get("seeds", 1)),
            "set": fixed, "vary": vary, "figure": fig, "description": sw.get("description", "")}


def _tag(v) -> str:
    return sc.value_text(v).replace("/", "_").replace(" ", "_")


def points(sw: dict) -> list[dict]:
    """Expand the sweep into points: [{'name', 'values' {key: v}, 'sets' [k=v, ...]}]."""
    keys = list(sw["vary"])
    lists = [sw["vary"][k] for k in keys]
    combos = list(zip(*lists)) if sw["mode"] == "zip" else list(itertools.product(*lists))
    if not keys:
        combos = [()]
    pts = []
    width = max(3, len(str(len(combos) - 1)))
    for i, combo in enumerate(combos):
        values = dict(zip(keys, combo))
        tag = "_".join(f"{k.split('.')[-1]}-{_tag(v)}" for k, v in values.items())
        name = f"p{i:0{width}d}" + (f"_{tag}" if tag else "")
        sets = sc.overrides(sw["set"]) + sc.overrides(values)
        pts.append({"name": name, "values": values, "sets": sets})
    return pts


def units(sw: dict, pts: list[dict]) -> list[dict]:
    """The runs of the points: the points themselves, or with [sweep] seeds = K > 1, K runs per
    point (<point>__s<seed>, seeds run.seed, run.seed + 1, ...) that are merged into <point>
    (results.merge: means, errors from the spread over the seeds, also for the profiles)."""
    K = sw.get("seeds", 1)
    if K <= 1:
        return pts
    out = []
    for p in pts:
        seed0 = sc.load(sw["scene"], p["sets"])["run"]["seed"]
        for k in range(K):
            out.append({"name": f"{p['name']}__s{seed0 + k}", "values": p["values"],
                        "sets": p["sets"] + [f"run.seed={seed0 + k}"], "parent": p["name"]})
    return out


def merge_points(sw: dict, pts: list[dict], us: list[dict], out: Path) -> None:
    if sw.get("seeds", 1) <= 1:
        return
    for p in pts:
        dirs = [out / u["name"] for u in us if u.get("parent") == p["name"]]
        if not all((d / "summary.json").exists() for d in dirs):
            continue
        final = out / p["name"]
        if (final / "summary.json").exists() and all(
                (d / "summary.json").stat().st_mtime <= (final / "summary.json").stat().st_mtime
                for d in dirs):
            continue
        tmp = out / (p["name"] + ".merging")
        if tmp.exists():
            shutil.rmtree(tmp)
        res.merge(dirs, tmp)
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)


def validate_points(sw: dict, pts: list[dict]) -> None:
    """Every point's scene must load (fails early, naming the key)."""
    for p in pts:
        try:
            sc.load(sw["scene"], p["sets"])
        except sc.SceneError as e:
            raise SweepError(f"{sw['path']}: point {p['name']}: {e}") from None


def point_command(sw: dict, p: dict, out_dir: str, launcher: str | None = None) -> list[str]:
    exe = shlex.split(launcher) if launcher else [sys.executable, "-m", "granvib"]
    cmd = exe + ["run", str(sw["scene"]), "--engine", sw["engine"], "--out", out_dir, "--quiet"]
    for s in p["sets"]:
        cmd += ["--set", s]
    if sw["engine"] == "soft":
        cmd += ["--np", str(sw["np"])]
    return cmd


def is_done(out: Path, p: dict) -> bool:
    return (out / p["name"] / "summary.json").exists()


def _incompatible_checkpoint(log: Path) -> bool:
    try:
        tail = log.read_text(errors="replace")[-4000:]
    except OSError:
        return False
    return "checkpoint version" in tail and "not supported" in tail


def _run_engine(sw: dict, p: dict, out: Path, tmp: Path, resume: bool, append: bool) -> int:
    tmp.mkdir(parents=True, exist_ok=True)
    cmd = point_command(sw, p, str(tmp)) + (["--resume"] if resume else [])
    env = dict(os.environ)
    from . import repo_root
    env["PYTHONPATH"] = str(repo_root() / "python") + (
        os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    with open(out / (p["name"] + ".log"), "a" if append else "w") as log:
        log.write(" ".join(shlex.quote(c) for c in cmd) + "\n")
        log.flush()
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True, preexec_fn=die_with_parent)
        with _LOCK:
            _ACTIVE.add(proc)
        try:
            return proc.wait()
        finally:
            with _LOCK:
                _ACTIVE.discard(proc)


def run_point(sw: dict, p: dict, out: Path) -> tuple[str, int, str]:
    final = out / p["name"]
    tmp = out / (p["name"] + ".partial")
    if is_done(out, p):
        return p["name"], 0, "done before"
    # an interrupted hard point whose engine left a checkpoint (SIGTERM/SIGINT) is continued
    # (granvib-edmd --resume: bit for bit the uninterrupted trajectory); anything else restarts
    resume = (sw["engine"] == "hard" and (tmp / "checkpoint.bin").exists()
              and (tmp / "scene.toml").exists() and not (tmp / "summary.json").exists())
    if tmp.exists() and not resume:
        shutil.rmtree(tmp)
    if final.exists():          # a folder without summary.json: an unfinished earlier run
        shutil.rmtree(final)
    rc = _run_engine(sw, p, out, tmp, resume, append=resume)
    if rc != 0 and resume and _incompatible_checkpoint(out / (p["name"] + ".log")):
        # a checkpoint written by another engine build cannot be continued: start the point over
        with open(out / (p["name"] + ".log"), "a") as log:
            log.write("granvib sweep: the checkpoint is from another engine version; "
                      "restarting the point from t = 0\n")
        shutil.rmtree(tmp)
        resume = False
        rc = _run_engine(sw, p, out, tmp, resume, append=True)
    if rc == 0 and (tmp / "summary.json").exists():
        os.replace(tmp, final)
        return p["name"], 0, "resumed" if resume else "ran"
    return p["name"], rc or 1, f"failed (see {out / (p['name'] + '.log')})"


def write_workflow(sw: dict, pts: list[dict], out: Path) -> None:
    """points.tsv (name, --set list), commands.txt (one shell command per point, for a batch
    array job) and a Snakefile (snakemake -s OUT/Snakefile -d OUT -j K)."""
    out.mkdir(parents=True, exist_ok=True)
    from . import repo_root
    launcher = str(repo_root() / "tools" / "granvib")
    with open(out / "points.tsv", "w") as f:
        f.write("# name\tsets (section.key=value ...)\n")
        for p in pts:
            f.write(p["name"] + "\t" + " ".join(p["sets"]) + "\n")
    with open(out / "commands.txt", "w") as f:
        for p in pts:
            tmp = str((out / (p["name"] + ".partial")).resolve())
            fin = str((out / p["name"]).resolve())
            cmd = point_command(sw, p, tmp, launcher)
            f.write(f"test -f {shlex.quote(fin)}/summary.json || {{ rm -rf {shlex.quote(tmp)} && "
                    + " ".join(shlex.quote(c) for c in cmd)
                    + f" && mv {shlex.quote(tmp)} {shlex.quote(fin)}; }}\n")
    pt = {p["name"]: p["sets"] for p in pts}
    threads = sw["np"] if sw["engine"] == "soft" else 1
    snake = f'''# Generated by `granvib sweep {sw["path"]}`; run the same points with Snakemake:
#   snakemake -s {out}/Snakefile -d {out} -j 2                 (local cores)
#   snakemake -s {out}/Snakefile -d {out} -j 100 --slurm    (Snakemake 7, as in Debian 12;
#       Snakemake >= 8: --executor slurm; any batch system: --cluster "sbatch -c {{threads}}")
# Each point is written to <name>.partial and renamed when complete, as `granvib sweep` does.
# With [sweep] seeds > 1 the rules are the single-seed runs <point>__s<seed>; afterwards
# `granvib sweep <file> --plot-only` merges them into the points and draws the figure.
POINTS = {json.dumps(pt, indent=4)}
GRANVIB = {launcher!r}
SCENE = {str(sw["scene"])!r}

rule all:
    input: expand("{{p}}/summary.json", p=POINTS)

rule point:
    output: "{{p}}/summary.json"
    threads: {threads}
    params: sets=lambda w: " ".join("--set " + s for s in POINTS[w.p])
    shell:
        "rm -rf {{wildcards.p}}.partial && "
        "{{GRANVIB}} run {{SCENE}} --engine {sw["engine"]} {{params.sets}}"
        "{" --np " + str(sw["np"]) if sw["engine"] == "soft" else ""} "
        "--out {{wildcards.p}}.partial --quiet && "
        "rm -rf {{wildcards.p}} && mv {{wildcards.p}}.partial {{wildcards.p}}"
'''
    (out / "Snakefile").write_text(snake)


def collect(sw: dict, pts: list[dict], out: Path) -> list[dict]:
    rows = []
    for p in pts:
        d = out / p["name"]
        if not (d / "summary.json").exists():
            continue
        s = res.read_summary(d)
        scene = sc.load(sw["scene"], p["sets"])
        row = {"point": p["name"], **p["values"], "v_b": sc.base_speed(scene)}
        for k in ("beta", "beta_err", "beta_wall", "P_b", "D_pp", "D_pp_par", "D_pp_perp",
                  "D_pw", "time", "delta_Phi", "delta_K_par", "delta_K_perp"):
            row[k] = s.get(k)
        # how far from a steady state the window is: stored energy change / energy input (the
        # output contract's steady.energy_drift), and the contract's verdict
        from . import contract
        st = s.get("steady") or contract.steadiness(s)
        row["unsteady"] = st.get("energy_drift")
        row["steady"] = st.get("verdict")
        row["T_x"] = (s.get("T") or {}).get("x")
        row["T_z"] = (s.get("T") or {}).get("z")
        row["wall_seconds"] = (s.get("performance") or {}).get("wall_seconds")
        row["engine"] = s.get("engine")
        rows.append(row)
    return rows


def write_csv(rows: list[dict], path: Path, comment: str = "") -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not rows:
        return
    keys = list(rows[0])
    with open(path, "w", newline="") as f:
        if comment:
            for line in comment.splitlines():
                f.write(f"# {line}\n")
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k) for k in keys})


def make_figure(sw: dict, pts: list[dict], rows: list[dict], out: Path) -> list[Path]:
    from . import plot
    fig = sw["figure"]
    if not fig:
        return []
    base = sw["path"].parent
    kind = fig.get("kind", "beta")
    fpath = base / fig.get("file", f"figures/{sw['name']}.png")
    fpath.parent.mkdir(parents=True, exist_ok=True)
    overrides = " ".join(f"{k}={sc.value_text(v)}" for k, v in sw["set"].items())
    title = fig.get("title", sw["name"]) + (f"\n[reduced run: {overrides}]" if overrides else "")
    if sw.get("seeds", 1) > 1:
        title += f" (mean of {sw['seeds']} seeds per point, bands +- 1 s.e.)"
    made = []
    data = base / fig["data"] if fig.get("data") else None
    if data is not None and data.suffix == "":
        data = data.with_suffix(".csv")
    files_dir = data.with_suffix("") if data is not None else None
    if fig.get("data"):
        write_csv(rows, data,
                  f"granvib sweep {sw['path'].name}: {len(rows)} of {len(pts)} points"
                  + (f"; overrides {overrides}" if overrides else ""))
    if kind == "beta":
        x = fig.get("x", next(iter(sw["vary"]), "v_b"))
        made.append(plot.beta_figure(rows, x, fig.get("series"), fpath,
                                     xlabel=fig.get("xlabel"), title=title,
                                     xscale=fig.get("xscale", "linear")))
    elif kind == "profiles":
        series = fig.get("series", next(iter(sw["vary"])))
        runs = []
        for p in pts:
            if (out / p["name"] / "summary.json").exists():
                lab = f"{plot.symbol(series)} = {sc.value_text(p['values'].get(series))}"
                if series == "base.frequency":
                    v = sc.base_speed(sc.load(sw["scene"], p["sets"]))
                    lab += f" (v_b = {v:.3g})"
                runs.append((lab, out / p["name"]))
        made.append(plot.profile_figure(runs, fpath, title=title, zmax=fig.get("zmax")))
        if fig.get("data"):
            dd = files_dir
            dd.mkdir(parents=True, exist_ok=True)
            for p in pts:
                src = out / p["name"] / "profiles_z.csv"
                if src.exists():
                    shutil.copyfile(src, dd / f"{p['name']}.csv")
    elif kind == "maps":
        for p in pts:
            d = out / p["name"]
            if (d / "summary.json").exists():
                files = plot.plot_run(d, out=d / "plots")
                for f in files:
                    dst = fpath.with_name(f"{fpath.stem}_{p['name']}_{f.name}")
                    shutil.copyfile(f, dst)
                    made.append(dst)
                if fig.get("data"):
                    dd = files_dir
                    dd.mkdir(parents=True, exist_ok=True)
                    for n in ("profiles_rz.csv", "profiles_z.csv", "summary.json"):
                        if (d / n).exists():
                            shutil.copyfile(d / n, dd / f"{p['name']}_{n}")
    else:
        raise SweepError(f"{sw['path']}: figure.kind = {kind!r}: must be beta, profiles or maps")
    return made


def _on_signal(signum, frame):
    stop_points(signal.SIGTERM)
    raise SystemExit(128 + signum)


def main(a) -> int:
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _on_signal)
        signal.signal(signal.SIGINT, _on_signal)
    sw = load(a.sweep, extra_set=a.set or [], vary_override=getattr(a, "vary", None) or [])
    if a.out:
        sw["out"] = Path(a.out)
    out = sw["out"]
    pts = points(sw)
    validate_points(sw, pts)
    us = units(sw, pts)
    write_workflow(sw, us, out)
    todo = [p for p in us if not is_done(out, p)]
    print(f"sweep {sw['name']}: {len(pts)} points, {len(us)} runs ({len(us) - len(todo)} done), "
          f"engine {sw['engine']}, out {out}", file=sys.stderr)
    if a.dry_run:
        for p in us:
            print(("done  " if is_done(out, p) else "todo  ") + p["name"] + "  " + " ".join(p["sets"]))
        print(f"workflow files: {out}/points.tsv, {out}/commands.txt, {out}/Snakefile")
        return 0
    failed = []
    if todo and not a.plot_only:
        ncores = os.cpu_count() or 1
        per = sw["np"] if sw["engine"] == "soft" else 1
        jobs = a.jobs or sw["jobs"] or max(1, ncores // per)
        bar = None
        if not a.quiet:
            try:
                from tqdm import tqdm
                bar = tqdm(total=len(todo), unit="point", desc=sw["name"], file=sys.stderr)
            except ImportError:
                pass
        with ThreadPoolExecutor(max_workers=jobs) as ex:
            futs = [ex.submit(run_point, sw, p, out) for p in todo]
            for f in as_completed(futs):
                name, rc, msg = f.result()
                if rc:
                    failed.append(name)
                    print(f"  {name}: {msg}", file=sys.stderr)
                if bar:
                    bar.update(1)
        if bar:
            bar.close()
    merge_points(sw, pts, us, out)
    rows = collect(sw, pts, out)
    write_csv(rows, out / "data.csv", f"granvib sweep {sw['path']}")
    for f in make_figure(sw, pts, rows, out):
        print(f)
    print(f"{len(rows)}/{len(pts)} points complete; table {out}/data.csv", file=sys.stderr)
    return 1 if failed else 0
