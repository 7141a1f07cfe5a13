"""The soft engine's outputs -> the output contract (output_contract.toml): summary.json from
ledger.dat (fix granvib/ledger and the global sums, every sample), the maps from map_T.dat and
map_P.dat (fix ave/chunk, one output per block), every error by the contract's block_ratio
estimator over the window's blocks of whole base periods."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import contract
from . import results as res
from . import scene as sc
from .soft_params import SoftError

SPHERE = math.pi / 6.0        # volume of a sphere of diameter 1


def read_series(path: Path) -> np.ndarray:
    rows = []
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            rows.append([float(x) for x in line.split()])
    return np.array(rows)


def read_chunks(path: Path) -> tuple[list[int], np.ndarray, list[str]]:
    """fix ave/chunk file -> (timesteps, array (blocks, chunks, columns), column names)."""
    names: list[str] = []
    steps, blocks, cur = [], [], None
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                t = line[1:].split()
                if t and t[0] == "Chunk":
                    names = t
                continue
            tok = line.split()
            if not tok:
                continue
            if len(tok) == 3:            # block header: timestep, chunks, total count
                if cur is not None:
                    blocks.append(cur)
                steps.append(int(tok[0]))
                cur = []
                continue
            cur.append([float(x) for x in tok])
    if cur is not None:
        blocks.append(cur)
    return steps, np.array(blocks, dtype=float), names


def sampled_columns(ext: dict | None = None) -> list[str]:
    """ledger.dat's sampled means after P_z: none for the smooth input; with the rough or
    polydisperse one (soft_input.extended_model) the mean I |omega|^2 / 3 per atom (trot), and
    per species k (with [[species]]) its mean m v_a^2 and I |omega|^2 / 3 (sp<k>_x, _y, _z, _rot)."""
    if not ext:
        return []
    out = ["trot"]
    if ext.get("groups"):
        for k in range(1, len(ext["species"]) + 1):
            out += [f"sp{k}_x", f"sp{k}_y", f"sp{k}_z", f"sp{k}_rot"]
    return out


def series_columns(ext: dict | None = None) -> list[str]:
    """ledger.dat's columns after the step: the ledger's vector, the mean m v_a^2 per atom, the
    total z momentum (and sampled_columns)."""
    return contract.ledger_columns() + ["mv2_x", "mv2_y", "mv2_z", "P_z"] + sampled_columns(ext)


def blocks(series: np.ndarray, p: dict, where: Path) -> dict:
    """The window's block sums from the sampled series: {name: per-block change} for every
    ledger column and P_z, 'length' (block lengths), 'mv2' (B, 3) sums over the block's samples,
    'samples' (B) sample counts, 'sampled' {name: (B) sums over the block's samples} of
    sampled_columns."""
    ext = p.get("extended")
    names = series_columns(ext)
    if series.shape[1] != 1 + len(names):
        raise SoftError(f"{where}: {series.shape[1]} columns; expected step + "
                        + ", ".join(names))
    steps = series[:, 0].astype(np.int64)
    B = p["blocks"]
    bounds = [p["neq"] + k * p["nfreq"] for k in range(B + 1)]
    rows = []
    for b in bounds:
        i = np.searchsorted(steps, b)
        if i >= len(steps) or steps[i] != b:
            raise SoftError(f"{where}: no sample at the block boundary step {b} (the run did not "
                            "reach the end of its window?)")
        rows.append(i)
    at = series[rows]                               # (B + 1, columns)
    col = {n: at[:, 1 + k] for k, n in enumerate(names)}
    out = {n: np.diff(v) for n, v in col.items()}
    out["length"] = np.diff(col["time"])
    i_mv = 1 + names.index("mv2_x")
    extra = sampled_columns(ext)
    mv2 = np.zeros((B, 3))
    cnt = np.zeros(B)
    samp = {n: np.zeros(B) for n in extra}
    for k in range(B):
        m = (steps > bounds[k]) & (steps <= bounds[k + 1])
        mv2[k] = series[m, i_mv:i_mv + 3].sum(axis=0)
        cnt[k] = m.sum()
        for n in extra:
            samp[n][k] = series[m, 1 + names.index(n)].sum()
    out["mv2"], out["samples"], out["sampled"] = mv2, cnt, samp
    out["_end"] = {n: float(v[-1] - v[0]) for n, v in col.items()}
    return out


def _pair(q):
    q, e = q
    return (None if not math.isfinite(q) else q), (None if not math.isfinite(e) else e)


def _spin_channel(bk: dict, led: dict, rate, P_b, D_pw) -> dict:
    """The contract's split of P_b and D_pw (par, perp, rot), D_pp_rot, rot_share, delta_K_rot
    from the ledger; a ledger without the base's and wall's split (EBASE_PERP, EBASE_ROT,
    EWALL_PAR, EWALL_ROT) books them as smooth: P_b_par = P_b, D_pw_perp = D_pw, the rest 0."""
    out = {}
    if "E_b_perp" in bk and "E_b_rot" in bk:
        out["P_b_perp"] = rate("E_b_perp")[0]
        out["P_b_rot"] = rate("E_b_rot")[0]
        out["P_b_par"] = (None if None in (P_b, out["P_b_perp"], out["P_b_rot"])
                          else P_b - out["P_b_perp"] - out["P_b_rot"])
    else:
        out.update(P_b_par=P_b, P_b_perp=0.0, P_b_rot=0.0)
    if "E_pw_par" in bk and "E_pw_rot" in bk:
        out["D_pw_par"] = rate("E_pw_par")[0]
        out["D_pw_rot"] = rate("E_pw_rot")[0]
        out["D_pw_perp"] = (None if None in (D_pw, out["D_pw_par"], out["D_pw_rot"])
                            else D_pw - out["D_pw_par"] - out["D_pw_rot"])
    else:
        out.update(D_pw_par=0.0, D_pw_perp=D_pw, D_pw_rot=0.0)
    if "E_pp_rot" in bk:
        out["D_pp_rot"], out["D_pp_rot_err"] = rate("E_pp_rot")
        tot = bk["E_pp_par"] + bk["E_pp_perp"] + bk["E_pp_rot"]
        out["rot_share"], out["rot_share_err"] = _pair(contract.block_ratio(bk["E_pp_rot"],
                                                                            tot))
        out["delta_K_rot"] = led["delta_K_rot"]
    else:
        out.update(D_pp_rot=0.0, D_pp_rot_err=0.0, rot_share=0.0, rot_share_err=0.0,
                   delta_K_rot=0.0)
    return out


def _species(scene: dict, bk: dict, ext: dict | None) -> dict:
    """summary.species: per [[species]] N, diameter, mass, T and T_err (x, y, z, rot; block_ratio
    over the samples). The per-species rates P_b, D_pw, D_pp (each particle's own energy change)
    and their shares are null: the LAMMPS styles tally the base's and wall's work in total and
    the pair power half to each atom of a contact, not by species."""
    sp = scene.get("species") or []
    out = {}
    for k, e in enumerate(sp, 1):
        T, Te = {}, {}
        for a in ("x", "y", "z", "rot"):
            col = f"sp{k}_{a}"
            if col in bk.get("sampled", {}):
                T[a], Te[a] = _pair(contract.block_ratio(bk["sampled"][col], bk["samples"]))
            else:
                T[a] = Te[a] = None
        out[e["name"]] = {"N": e["count"], "diameter": e["diameter"], "mass": e["mass"],
                          "T": T, "T_err": Te, "P_b": None, "D_pw": None, "D_pp": None,
                          "share": {"P_b": None, "D_pw": None, "D_pp": None}}
    return out


def collect(scene: dict, out: Path, p: dict, wall: float, np_: int) -> dict:
    """summary.json (and the profiles when maps are on) in the run folder out."""
    series = read_series(out / "ledger.dat")
    if series.size == 0:
        raise SoftError(f"{out}/ledger.dat is empty")
    bk = blocks(series, p, out / "ledger.dat")
    led = bk["_end"]
    t = led["time"]
    dt = bk["length"]
    br = contract.block_ratio
    N = scene["system"]["particles"]
    g = scene["system"]["gravity"]

    def rate(*names):
        return _pair(br(sum(bk[n] for n in names), dt))

    ext = p.get("extended")
    P_b, P_b_err = rate("E_b")
    rot = ["E_pp_rot"] if "E_pp_rot" in bk else []
    D_pp, D_pp_err = rate("E_pp_par", "E_pp_perp", *rot)
    D_par, D_par_err = rate("E_pp_par")
    D_perp, D_perp_err = rate("E_pp_perp")
    D_pw, D_pw_err = rate("E_pw")
    beta, beta_err = _pair(br(-bk["E_pp_perp"], bk["E_pp_par"]))
    beta_wall, beta_wall_err = _pair(br(-bk["E_pw"], bk["E_b"]))
    if contract.geometry(scene) == "periodic":    # no wall: undefined, as the hard engine writes
        beta_wall = beta_wall_err = None
    # total momentum: dP_z/dt = F_base - M g (pair forces cancel, a smooth wall has no z force;
    # M: the species' total mass, N for unit spheres). A rough wall's friction enters the same
    # balance, which then cannot give the base's part: null, as the expected value
    M = sum(e["count"] * e["mass"] for e in scene.get("species") or []) or N
    w = scene["wall"]
    rough_wall = (contract.geometry(scene) != "periodic" and (w.get("friction") or 0) > 0
                  and (w.get("tangential_restitution") or -1) > -1)
    F, F_err = (None, None) if rough_wall else _pair(br(M * g * dt + bk["P_z"], dt))
    T = {a: _pair(br(bk["mv2"][:, i], bk["samples"])) for i, a in enumerate("xyz")}
    if "trot" in bk["sampled"]:
        T["rot"] = _pair(br(bk["sampled"]["trot"], bk["samples"]))
    else:                          # smooth spheres do not spin (fix nve: omega stays 0)
        T["rot"] = (0.0, 0.0)
    spin = _spin_channel(bk, led, rate, P_b, D_pw)
    species = _species(scene, bk, ext)
    with np.errstate(invalid="ignore", divide="ignore"):
        betas = [float(-x / y) if y else None for x, y in zip(bk["E_pp_perp"], bk["E_pp_par"])]
    par_terms = sum(abs(led[k]) for k in ("E_pp_par", "E_b", "delta_K_par", "delta_Phi",
                                          "delta_U_elastic"))
    perp_terms = sum(abs(led[k]) for k in ("E_pp_perp", "E_pw", "delta_K_perp"))
    rot_terms = sum(abs(led.get(k, 0.0)) for k in ("E_pp_rot", "E_pw_rot", "E_b_rot",
                                                  "delta_K_rot"))
    w = dict(p["window"])
    summary = {
        "engine": "soft",
        "contract": contract.version(),
        "scene": dict({s: scene[s] for s in sc.SCHEMA},
                      **{k: scene[k] for k in ("species", "species_pair") if scene.get(k)}),
        "time": t,
        "t_start": p["neq"] * p["dt"],
        "t_end": (p["neq"] + p["navg"]) * p["dt"],
        "window": {k: w[k] for k in contract.read()["summary"]["window"]},
        "finished": True,
        "samples": int(bk["samples"].sum()),
        "P_b": P_b, "P_b_err": P_b_err,
        "D_pp": D_pp, "D_pp_err": D_pp_err,
        "D_pp_par": D_par, "D_pp_par_err": D_par_err,
        "D_pp_perp": D_perp, "D_pp_perp_err": D_perp_err,
        "D_pw": D_pw, "D_pw_err": D_pw_err,
        "delta_Phi": led["delta_Phi"],
        "delta_K_par": led["delta_K_par"],
        "delta_K_perp": led["delta_K_perp"],
        "beta": beta, "beta_err": beta_err,
        "beta_wall": beta_wall, "beta_wall_err": beta_wall_err,
        "balance": {"par_residual": led["par_residual"] / par_terms if par_terms else None,
                    "perp_residual": led["perp_residual"] / perp_terms if perp_terms else None,
                    "rot_residual": (led.get("rot_residual", 0.0) / rot_terms if rot_terms
                                     else 0.0),
                    "par_residual_abs": led["par_residual"],
                    "perp_residual_abs": led["perp_residual"],
                    "rot_residual_abs": led.get("rot_residual", 0.0)},
        "base_force_mean": F, "base_force_err": F_err,
        "base_force_expected": None if rough_wall else M * g,
        "T": {a: T[a][0] for a in ("x", "y", "z", "rot")},
        "T_err": {a: T[a][1] for a in ("x", "y", "z", "rot")},
        "steady": None,
        "counts": {"steps_equilibrate": p["neq"], "steps_average": p["navg"],
                   "samples": int(bk["samples"].sum()), "blocks": p["blocks"]},
        "performance": {"wall_seconds": wall, "steps": p["neq"] + p["navg"],
                        "steps_per_second": (p["neq"] + p["navg"]) / wall if wall > 0 else None,
                        "atom_steps_per_second":
                            N * (p["neq"] + p["navg"]) / wall if wall > 0 else None,
                        "np": np_},
        "soft": {"tc": p["tc"], "tc_wall": p["tc_wall"], "tc_base": p["tc_base"], "dt": p["dt"],
                 "kn_pp": p["kn_pp"], "gamma_pp": p["gamma_pp"],
                 "kn_wall": p["kn_wall"], "kn_base": p["kn_base"], "level": p["level"],
                 "level_file": p["level_file"], "np": np_,
                 "start_from": p.get("start_from"),
                 "pairs": [{k: r[k] for k in ("i", "j", "c", "mu", "beta0", "meff", "kn",
                                              "gamma_n", "kt", "gamma_t")}
                           for r in ext["pairs"]] if ext else None,
                 "wall_tangential": (ext or {}).get("wall"),
                 "base_tangential": (ext or {}).get("base")},
        "scene_file": scene.get("_meta", {}).get("file"),
        "overrides": scene.get("_meta", {}).get("overrides", []),
        "ledger_fix": led,
        "delta_U_elastic": led["delta_U_elastic"],
        "beta_blocks": betas,
    }
    summary.update(spin)
    summary["species"] = species
    summary["steady"] = contract.steadiness(summary)
    if scene["soft"]["maps"] and (out / "map_T.dat").exists() and (out / "map_P.dat").exists():
        write_maps(scene, out, p)
    res.write_json_atomic(out / "summary.json", summary)
    return summary


def write_maps(scene: dict, out: Path, p: dict) -> None:
    """The (lateral, z) map and the z profile by the contract's bins and columns, each value and
    its error by block_ratio over the blocks (one fix ave/chunk output per block)."""
    bb = contract.bins(scene)
    files = contract.profile_files(scene)
    nr, nz = bb["nr"], bb["nz"]
    _, Tc, _ = read_chunks(out / "map_T.dat")
    _, Pc, _ = read_chunks(out / "map_P.dat")
    for name, arr in (("map_T.dat", Tc), ("map_P.dat", Pc)):
        if arr.ndim != 3 or arr.shape[1] != nr * nz:
            raise SoftError(f"{out}/{name}: {arr.shape[1] if arr.ndim == 3 else 0} chunks; the "
                            f"contract's bins are {nr} x {nz}")
    B = min(len(Tc), len(Pc), p["blocks"])
    Tc, Pc = Tc[:B], Pc[:B]
    order = Tc[0, :, 0].astype(int) - 1            # chunk id - 1 = lateral * nz + z
    Tc, Pc = Tc[:, np.argsort(order)], Pc[:, np.argsort(Pc[0, :, 0].astype(int) - 1)]
    # LAMMPS' bins are the contract's: its chunk centres (full-width lateral bins, coordinates
    # from the bins' origin) against the contract's edges
    lat_c = Tc[0, :, 1] - Tc[0, 0, 1]
    z_c = Tc[0, :, 2]
    want_lat = np.repeat(np.arange(nr) * bb["dr"], nz)
    want_z = np.tile(bb["z_centres"], nr)
    if not (np.allclose(lat_c, want_lat, atol=1e-9) and np.allclose(z_c, want_z, atol=1e-9)):
        raise SoftError(f"{out}/map_T.dat: the chunks' centres are not the contract's bins "
                        f"({bb['nr']} x {bb['nz']} of {bb['dr']:g} x {bb['dz']:g})")
    nrep = p["nfreq"] // p["sample_every"]
    cnt = Tc[:, :, 3] * nrep                       # particle samples per block and bin
    mv2 = Tc[:, :, 4:7] * cnt[:, :, None]          # sum of m v_a^2 over them
    ext = p.get("extended")
    if ext:                                        # columns v_trot v_vol after v_mvz2
        trot = Tc[:, :, 7] * cnt                   # sum of I |omega|^2 / 3
        svol = Tc[:, :, 8] * cnt / SPHERE          # sum of the atoms' volumes, in pi d^3 / 6
    else:                                          # one kind of smooth sphere: no spin
        trot = np.zeros_like(cnt)
        svol = cnt
    pw = Pc[:, :, 4:6]                             # mean summed power of the bin in the block
    vol = np.repeat(bb["volume"], nz)              # lateral slowest, z fastest
    ones = np.ones(B)
    br = contract.block_ratio
    with np.errstate(invalid="ignore", divide="ignore"):
        eta, eta_e = br(svol, ones * nrep)
        eta, eta_e = eta * SPHERE / vol, eta_e * SPHERE / vol
        Tq = [br(mv2[:, :, a], cnt) for a in range(3)]
        Tr = br(trot, cnt)
        Dq = [br(pw[:, :, a], ones) for a in range(2)]
    lat = np.repeat(bb["r_centres"], nz)
    zc = np.tile(bb["z_centres"], nr)
    cols = {bb["lateral"]: lat, "z": zc, "eta": eta,
            "T_x": Tq[0][0], "T_y": Tq[1][0], "T_z": Tq[2][0],
            "D_pp_par": Dq[0][0] / vol, "D_pp_perp": Dq[1][0] / vol,
            "eta_err": eta_e, "T_x_err": Tq[0][1], "T_y_err": Tq[1][1], "T_z_err": Tq[2][1],
            "D_pp_par_err": Dq[0][1] / vol, "D_pp_perp_err": Dq[1][1] / vol,
            "T_rot": Tr[0], "T_rot_err": Tr[1]}
    cols = {c: cols[c] for c in files["map"]["columns"]}
    geo = ("periodic box: x from its low edge" if bb["geometry"] == "periodic"
           else "cylinder: annuli from the axis")
    com = [f"GRANVIB soft engine (LAMMPS): ({bb['lateral']}, z) maps over t = "
           f"{p['navg'] * p['dt']:.6g}, {B} blocks; {geo}, width {bb['dr']:g} (the last bin "
           f"truncated at {bb['L']:g}), z from the mean base height, width {bb['dz']:g}",
           "eta: packing fraction; T_a = m <v_a^2> (m g d), nan where never occupied",
           "D_pp_par, D_pp_perp: pair-contact power into z / x,y kinetic energy per unit volume "
           "(m g d / (sqrt(d/g) d^3)), attributed half to each atom of a contact",
           "*_err: block_ratio estimator over the blocks (output_contract.toml)"]
    res.write_profile(out / files["map"]["file"], cols, com)
    # the z profile: sums over the lateral bins of each layer
    cnt3 = cnt.reshape(B, nr, nz).sum(axis=1)
    vol3 = svol.reshape(B, nr, nz).sum(axis=1)
    rot3 = trot.reshape(B, nr, nz).sum(axis=1)
    mv3 = mv2.reshape(B, nr, nz, 3).sum(axis=1)
    pw3 = pw.reshape(B, nr, nz, 2).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        e, ee = br(vol3, ones * nrep)
        Tz = [br(mv3[:, :, a], cnt3) for a in range(3)]
        Trz = br(rot3, cnt3)
        Dz = [br(pw3[:, :, a], ones) for a in range(2)]
    s = SPHERE / bb["slab"]
    Z = {"z": bb["z_centres"], "eta": e * s, "T_x": Tz[0][0], "T_y": Tz[1][0], "T_z": Tz[2][0],
         "D_pp_par": Dz[0][0] / bb["dz"], "D_pp_perp": Dz[1][0] / bb["dz"],
         "eta_err": ee * s, "T_x_err": Tz[0][1], "T_y_err": Tz[1][1], "T_z_err": Tz[2][1],
         "D_pp_par_err": Dz[0][1] / bb["dz"], "D_pp_perp_err": Dz[1][1] / bb["dz"],
         "T_rot": Trz[0], "T_rot_err": Trz[1]}
    Z = {c: Z[c] for c in files["z"]["columns"]}
    com = com[:2] + ["D_pp_par(z), D_pp_perp(z): the layer's pair-contact power / dz (m g d / "
                     "(sqrt(d/g) d)), so that Sum D(z) dz = D_pp", com[3]]
    res.write_profile(out / files["z"]["file"], Z, com)
    if ext and ext.get("groups") and len(ext["species"]) >= 2:
        write_species_profiles(scene, out, p, com)


def write_species_profiles(scene: dict, out: Path, p: dict, com: list[str]) -> None:
    """profiles_z.{name}.csv per species from map_S_<k>.dat (fix ave/chunk over the species'
    group, one output per block): its packing fraction (its spheres' volume), m <v_a^2> and
    I |omega|^2 / 3, errors by block_ratio."""
    bb = contract.bins(scene)
    spec = contract.read()["profiles"]["species"]
    nrep = p["nfreq"] // p["sample_every"]
    br = contract.block_ratio
    for k, e in enumerate(p["extended"]["species"], 1):
        f = out / f"map_S_{k}.dat"
        if not f.exists():
            raise SoftError(f"{f}: missing (the species {e['name']}'s z profile)")
        _, S, _ = read_chunks(f)
        if S.ndim != 3 or S.shape[1] != bb["nz"]:
            raise SoftError(f"{f}: {S.shape[1] if S.ndim == 3 else 0} chunks; the contract's z "
                            f"bins are {bb['nz']}")
        B = min(len(S), p["blocks"])
        S = S[:B][:, np.argsort(S[0, :, 0].astype(int) - 1)]
        cnt = S[:, :, 2] * nrep
        ones = np.ones(B)
        with np.errstate(invalid="ignore", divide="ignore"):
            eta, eta_e = br(cnt, ones * nrep)
            s = math.pi * e["diameter"] ** 3 / 6.0 / bb["slab"]
            T = [br(S[:, :, 3 + a] * cnt, cnt) for a in range(4)]
        cols = {"z": bb["z_centres"], "eta": eta * s, "T_x": T[0][0], "T_y": T[1][0],
                "T_z": T[2][0], "T_rot": T[3][0], "eta_err": eta_e * s, "T_x_err": T[0][1],
                "T_y_err": T[1][1], "T_z_err": T[2][1], "T_rot_err": T[3][1]}
        cols = {c: cols[c] for c in spec["columns"]}
        head = [f"GRANVIB soft engine (LAMMPS): z profile of the species {e['name']} (d = "
                f"{e['diameter']:g}, m = {e['mass']:g}, N = {e['count']})"] + com[1:2] + [
                "T_rot = <I |omega|^2> / 3", com[-1]]
        res.write_profile(out / spec["file"].format(name=e["name"]), cols, head)
