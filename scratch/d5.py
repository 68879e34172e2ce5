import numpy as np, kdtransfer as kd, warnings, sys
warnings.simplefilter("ignore")
tilt = float(sys.argv[1]); rate = float(sys.argv[2])
scn = kd.sim.Scenario.line_drawing(force=8.0, surface_tilt_deg=tilt, controller_rate=rate)
res = kd.sim.simulate(scn, seed=0, raise_on_warning=False)
ts = res.tip_true_surface; tn = res.tip_surface
ph = res.phase
ks = np.flatnonzero(np.diff(ph.astype(int)) != 0)
print("phase changes", [(round(res.t[k+1],3), int(ph[k+1])) for k in ks])
k0 = ks[0] if len(ks) else 0
for k in range(max(0,k0-50), min(res.n_ticks, k0+1500), 40):
    print(f"{res.t[k]:.3f} ph {ph[k]} told_z {1e3*tn[k,2]:7.2f} true_h {1e3*ts[k,2]:7.2f} meas {res.measured_force[k]:6.2f} true {res.contact_force[k]:6.2f} x {1e3*tn[k,0]:.1f} sp {1e3*res.setpoint_p[k,0]:.1f} status {res.status[k]}")
