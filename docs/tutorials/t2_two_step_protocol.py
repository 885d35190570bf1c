"""
A two-step cooling protocol and its generations
===============================================

Cooling slowly and then fast gives two generations of cavitated droplets (the paper's Fig. 5):
the first grows large, the second starts late and stays small. The reduced cell model
(:func:`elastocav.reduced.solve_generations`) splits the cavitated droplets into generations and
gives each its density and final radius, in seconds.
"""

# %%
# The protocol: ``alpha`` until the first switch time, then each ``(t_k, alpha_k)`` of
# ``rate_changes``. Here the Fig. 5 set: E = 80 kPa, 7.77e-6 1/(s ν) until 960 s, then 3.11e-5.
import matplotlib.pyplot as plt

from elastocav import get_preset
from elastocav.reduced import solve_generations

params = get_preset("fig5_double_quench")
print("alpha =", params.alpha, "1/(s nu); then", params.rate_changes, "(s, 1/(s nu))")
print(f"end of the quench t_final = {params.t_final:.0f} s")

# %%
# Coarse cells are enough for a first look (``n_cells=8, rtol=0.03``: the tradeoff table measured
# the same errors as the default resolution).
gen = solve_generations(params, n_cells=8, rtol=0.03)
print("generation | rate segment | n [1/um^3] | onset [s] | final R [um]")
for g in range(gen.n_generations):
    print(
        f"{g + 1:10d} | {int(gen.segments[g]) + 1:12d} | {gen.densities[g]:.3e}"
        f" | {gen.onset_times[g]:9.0f} | {gen.final_radii[g]:.2f}"
    )

# %%
# The two generations as a size distribution of delta peaks (the 3D model adds the spread).
fig, ax = plt.subplots(figsize=(5, 3), constrained_layout=True)
ax.bar(gen.final_radii, gen.densities, width=0.3, color=["C0", "C1"][: gen.n_generations])
ax.set(xlabel="final radius $R$ [µm]", ylabel="density $n$ [µm⁻³]", title="generations")
plt.show()
