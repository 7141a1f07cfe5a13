#!/usr/bin/env bash
# Reduced variants of the paper's sweeps, for a quick look: every figure's sweep file as it is,
# with shorter windows or fewer points. The v_b = 1.57 figures (maps, D(z) vs
# N, c, c_w) use the paper-like window of the headline scene (equilibrate 100, average 400);
# the beta sweeps use fewer N values and a shorter window (equilibrate 50, average 100).
# The full figures: tools/granvib sweep examples/paper/<file>.toml (no --vary/--set).
set -u
cd "$(dirname "$0")/../.."
G=tools/granvib
out=runs/paper-reduced
short=(--set run.equilibrate=50 --set run.average=100)
Ns=system.particles=700,2100,4200
$G sweep examples/paper/fig02_06_maps_N2100.toml  --quiet --out $out/fig02_06_maps_N2100
$G sweep examples/paper/fig07_profiles_vs_N.toml  --quiet --out $out/fig07_profiles_vs_N
$G sweep examples/paper/fig09_profiles_vs_c.toml  --quiet --out $out/fig09_profiles_vs_c
$G sweep examples/paper/fig10_profiles_vs_cw.toml --quiet --out $out/fig10_profiles_vs_cw
$G sweep examples/paper/fig04_beta_vs_c.toml      --quiet --out $out/fig04_beta_vs_c  --vary $Ns "${short[@]}"
$G sweep examples/paper/fig05_beta_vs_cw.toml     --quiet --out $out/fig05_beta_vs_cw --vary $Ns "${short[@]}"
$G sweep examples/paper/fig03_beta_vs_vb.toml     --quiet --out $out/fig03_all --vary system.particles=700,1400,2100,4200 "${short[@]}"
$G sweep examples/paper/fig08_profiles_vs_vb.toml --quiet --out $out/fig08_profiles_vs_vb "${short[@]}"
# hard against soft at v_b = 1.57; tables/plots in runs/tradeoff-N*/ (copied to tradeoff/)
$G tradeoff examples/scenes/headline.toml --set system.particles=700 "${short[@]}" --levels 1e-2 3e-3 1e-3 --out runs/tradeoff-N700
$G tradeoff examples/scenes/headline.toml "${short[@]}" --levels 1e-2 3e-3 1e-3 --out runs/tradeoff-N2100
