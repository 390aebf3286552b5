# Sourced by the scripts that make DEM recordings of the quick model: quick.toml's fixed keys and the
# parameter set tests/data/quick_params.toml as `calibrate simulate` overrides (the whole 8 mm travel:
# no force-drop stop), and sim / rec helpers. Needs C (the calibrate binary) and runs from the root.
M="--set particles.length_mm=16 --set walls.blade.center_mm=[4.0,0.0,8.0] --set simulation.speed_scale=2000
   --set output.vtk_every_steps=0 --set particles.jitter_fraction=0.05 --set stop.force_drop_fraction=0
   --set bonds.normal_stiffness_N_m3=3.092e10 --set bonds.tangential_stiffness_N_m3=4.452e10
   --set bonds.critical_normal_stress_Pa=2e6 --set bonds.critical_tangential_stress_Pa=2e6 --set bonds.radius_mm=0.496"
sim() { "$C" simulate examples/rice_straw/shear.toml $M "$@" > /dev/null; }
rec() { "$C" synthesize-recording --speed 240 "$@" > /dev/null; }
