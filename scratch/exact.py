import sys, math, warnings
warnings.simplefilter("ignore")
sys.path.insert(0, "benchmarks")
import scenario_table as st
names = sys.argv[1:]
rows = dict(st.SCENARIOS)
for n in names:
    m = st.simulate(rows[n]).metrics
    print(f"{n}: force {m['force_rmse']:.5f} N, path {1e3*m['path_rmse']:.4f} mm")
