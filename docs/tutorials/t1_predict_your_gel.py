"""
Predict n and R for your own gel
================================

The SI theory gives the density ``n`` of cavitated droplets and their final radius in
milliseconds. Here: a softer gel than the paper's (E = 50 kPa, pressures scaling with E as in
Fig. 6A), over two decades of cooling rates.

Units: µm, s, Pa, concentrations in 1/ν; rates ``alpha`` in 1/(s ν), densities in 1/µm³.
"""

# %%
# Your gel: start from the paper's Fig. 2 Breakage set and change what you measured.
# ``with_stiffness`` scales ``P_cav_min``, ``P_inf`` and ``eta`` with the Young's modulus.
import matplotlib.pyplot as plt
import numpy as np

from elastocav import Parameters
from elastocav.theory import predict_density, solve_density_many

gel = Parameters().with_stiffness(50e3)
print(f"E = {gel.E:.0f} Pa, P_cav_min = {gel.P_cav_min:.0f} Pa, P_inf = {gel.P_inf:.0f} Pa")

# %%
# One prediction holds n, the cell radius L, the first cavitation time and the final radius.
pred = predict_density(gel)
print(f"n = {pred.n:.3e} 1/um^3, R_final = {pred.R_final:.2f} um, t_cav = {pred.t_cav:.0f} s")

# %%
# Many cooling rates at once: ``solve_density_many`` vectorises over any parameter.
rates = np.geomspace(1e-6, 1e-4, 25)
n = solve_density_many(gel, alpha=rates)
R = np.array([predict_density(gel.replace(alpha=a)).R_final for a in rates])

fig, (ax_n, ax_r) = plt.subplots(1, 2, figsize=(8, 3.2), constrained_layout=True)
ax_n.loglog(rates, n, "C3-")
ax_n.set(xlabel=r"cooling rate $\alpha$ [s⁻¹ ν⁻¹]", ylabel="density $n$ [µm⁻³]")
ax_r.semilogx(rates, R, "C0-")
ax_r.set(xlabel=r"cooling rate $\alpha$ [s⁻¹ ν⁻¹]", ylabel="final radius $R$ [µm]")
fig.suptitle("SI theory, E = 50 kPa")
plt.show()

# %%
# Faster cooling cavitates more droplets, which then share the excess material: smaller drops.
# The theory overestimates n by about 70 % against the 3D model (Getting started); tutorial 3
# checks one point.
