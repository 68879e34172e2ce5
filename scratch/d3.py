import numpy as np, kdtransfer as kd, warnings
warnings.simplefilter("ignore")
scn = kd.sim.Scenario.line_drawing(force=8.0, surface_tilt_deg=-15)
res = kd.sim.simulate(scn, seed=0, raise_on_warning=False)
ts = res.tip_true_surface; tn = res.tip_surface
for k in range(0, res.n_ticks, 150):
    print(f"{res.t[k]:.3f} told_z {1e3*tn[k,2]:7.2f} true_h {1e3*ts[k,2]:7.2f} meas {res.measured_force[k]:6.2f} true {res.contact_force[k]:6.2f} phase {res.phase[k]} x {1e3*tn[k,0]:.1f} sp {1e3*res.setpoint_p[k,0]:.1f}")
