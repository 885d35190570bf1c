"""The split 3D loop (state / dynamics / steppers / loop / observers) gives bit-identical results.

``REFERENCE`` holds SHA-256 digests of every array of a result (radii, cavitation times, field
snapshots, nucleation times) and the step diagnostics, recorded from the monolithic
``simulate_droplets`` on main at commit 5ce469a (before the split) with

    git -C /work/main show 5ce469a:validation/simulate.py  # the code that produced them
    python tests/validation/test_loop_identity.py          # this file, run in a 5ce469a checkout

(the file was copied into that checkout; it uses only the public API that existed there). The
scene "fast_point" was dropped when the fast integrator began refusing the point coupling (issue
10.2). The
digests compare bit for bit: the refactor moves code, not arithmetic. They are specific to the
numpy/scipy builds and CPU of the machine that recorded them (pocketfft and einsum may order sums
differently elsewhere); on another build, regenerate them from 5ce469a with the command above.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from elastocav import get_preset
from elastocav.validation import Box, Droplets, SolverConfig, sample_droplets, simulate_droplets
from elastocav.validation.nucleation import sample_nucleation

# the default when the references were recorded; named since etd2 became the default
LIE = SolverConfig(integrator="fast")


def _digest(a) -> str:
    return hashlib.sha256(np.ascontiguousarray(np.asarray(a, dtype=float)).tobytes()).hexdigest()


def _fingerprint(res) -> dict:
    d = res.diagnostics
    return {
        "radii": _digest(res.radii),
        "times": _digest(res.times),
        "cavitation_times": _digest(res.cavitation_times),
        "fields": _digest(res.fields),
        "nucleation_times": _digest(res.nucleation_times),
        "steps": d["steps"],
        "dt_min": repr(d["dt_min"]),
        "dt_max": repr(d["dt_max"]),
        "material_final": repr(d["material_final"]),
        "stop_reason": d["stop_reason"],
    }


def _scene(name: str):
    """The result of scenario ``name`` (each a few seconds at most)."""
    fig3 = get_preset("fig3_breakage")
    if name in ("fast_sphere", "explicit_sphere", "explicit_point"):
        integrator, coupling = name.split("_")
        droplets = sample_droplets(fig3, 60.0, rng=11)
        t_end = 250.0 if integrator == "fast" else 60.0
        return simulate_droplets(
            fig3,
            Box(length=60.0, spacing=6.0),
            droplets,
            t_end=t_end,
            save_times=np.linspace(0, t_end, 11),
            field_times=[t_end / 2],
            config=SolverConfig(integrator=integrator, coupling=coupling),
        )
    if name == "fast_periodic_max_steps":
        droplets = sample_droplets(fig3, 48.0, rng=2)
        return simulate_droplets(
            fig3,
            Box(length=48.0, spacing=4.0, periodic=True),
            droplets,
            t_end=fig3.t_final,
            max_steps=300,
            config=LIE,
        )
    if name == "neo_hookean":
        nh = get_preset("fig3_neo_hookean")
        return simulate_droplets(
            nh,
            Box(length=100.0, spacing=5.0),
            sample_droplets(nh, 100.0, rng=4),
            t_end=300.0,
            config=LIE,
        )
    if name == "nucleation":
        p = get_preset("si_nucleation_breakage")
        events = sample_nucleation(p, 40.0, rate=0.5, t_end=60.0, rng=3)
        none = Droplets(positions=np.zeros((0, 3)), thresholds=np.zeros(0))
        return simulate_droplets(
            p,
            Box(length=40.0, spacing=5.0),
            none,
            t_end=60.0,
            nucleation=events,
            save_times=np.linspace(0, 60.0, 11),
            config=LIE,
        )
    raise KeyError(name)


SCENES = (
    "fast_sphere",
    "explicit_sphere",
    "explicit_point",
    "fast_periodic_max_steps",
    "neo_hookean",
    "nucleation",
)

REFERENCE: dict = {
    "fast_sphere": {
        "radii": "bd389bfb152907b3a8672162ad49a6237023c21a40167442df1112e8085a945e",
        "times": "6e14696747bb5316708c041c846cb5272e2ae040820d4c828f6cb972757fb98c",
        "cavitation_times": "c17b332e661df7b9f6e0614edc234b9c70fe16d8dbde8665f224c5601b3a01d7",
        "fields": "c10e667dbdbf16f674f8c3f51f0bdb48aa8b0d0d2724f6466ee3b33640cebd0d",
        "nucleation_times": "9447548f9ede2c5e87f258ff415305ae357e1f509957263939ad694649a97660",
        "steps": 379,
        "dt_min": "0.009290680585958758",
        "dt_max": "2.0",
        "material_final": "15056.718482940256",
        "stop_reason": "t_end",
    },
    "explicit_sphere": {
        "radii": "75a2f74b4df1cd95c16ecb01d02d2d15f70c585bc3d5a185f1f150a0c8c490a4",
        "times": "c6164083fb10517246a3a657fd3e46539d06303cafb1641bf81d8eaeae564bb5",
        "cavitation_times": "9447548f9ede2c5e87f258ff415305ae357e1f509957263939ad694649a97660",
        "fields": "303dfd3fdd27dffc5b599bf53957545664f6e1b4ea4fd644b28f2ef8ba4ad51a",
        "nucleation_times": "9447548f9ede2c5e87f258ff415305ae357e1f509957263939ad694649a97660",
        "steps": 2359,
        "dt_min": "0.0046988031706334255",
        "dt_max": "0.02729367994126871",
        "material_final": "15056.718482937877",
        "stop_reason": "t_end",
    },
    "explicit_point": {
        "radii": "da6eb1d5ac1762f1cce87cf073e8954a3bb1b2839fc6b3838bc4ac12f232904d",
        "times": "c6164083fb10517246a3a657fd3e46539d06303cafb1641bf81d8eaeae564bb5",
        "cavitation_times": "9447548f9ede2c5e87f258ff415305ae357e1f509957263939ad694649a97660",
        "fields": "390fa30b386572d6964b324e4ada3ccdee1bc22dc0eb15fa458b78f18784dd79",
        "nucleation_times": "9447548f9ede2c5e87f258ff415305ae357e1f509957263939ad694649a97660",
        "steps": 2351,
        "dt_min": "0.004120877539184775",
        "dt_max": "0.02735893523393068",
        "material_final": "15056.718482937877",
        "stop_reason": "t_end",
    },
    "fast_periodic_max_steps": {
        "radii": "84867a43721d06afc8ad3efee508e1d96b2c707094f9f15903aa6733d712c1f6",
        "times": "acf1f93ea41c2d81dbc27d8450bbe0459fa44d1f8c369e3fed97f081fed22d0c",
        "cavitation_times": "83ba7ef06d85668abfd278fcc6691ea6c28a91b1b41ecf5f9a98258a3e74bc33",
        "fields": "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855",
        "nucleation_times": "9a4ef647c2b50f75e0e557a121130ce881fb12894b221a01577fc98562fc51a3",
        "steps": 300,
        "dt_min": "0.009290680585958758",
        "dt_max": "1.5422108254079407",
        "material_final": "7709.042443558823",
        "stop_reason": "max_steps",
    },
    "neo_hookean": {
        "radii": "e6954a7582cf6da89728bd3cd6b67036fb34c8186fa33c91e91eec23c3671cbc",
        "times": "c8b066479579e1923930a9ef3677164f57296d61fc9612cab76d932e5c85701d",
        "cavitation_times": "9d953c5b30f0d7599c7929f4e06e87c56c65a665a172bdb73a996c2f8a103003",
        "fields": "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855",
        "nucleation_times": "d83475c443ac887100a9f7164978dabc06d0666c9093cf541d53f6388c185da0",
        "steps": 454,
        "dt_min": "0.0034111020793829994",
        "dt_max": "2.0",
        "material_final": "69706.44715121058",
        "stop_reason": "t_end",
    },
    "nucleation": {
        "radii": "d8031d0aba147b4d1861d7aef38eb5e071a5e22eff92e2d33f5aa384a6e9ca38",
        "times": "c6164083fb10517246a3a657fd3e46539d06303cafb1641bf81d8eaeae564bb5",
        "cavitation_times": "5c86b34ecdcb2909541cfcf36211c4ccfd1e48fd9b9658cea11a1420adbe0b1a",
        "fields": "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855",
        "nucleation_times": "45539a9baa14f037cd392f4ac77637aade54702fef8c49f5e656986c61d0184d",
        "steps": 3446,
        "dt_min": "0.000358500053138755",
        "dt_max": "0.5075536786322772",
        "material_final": "4461.210204940274",
        "stop_reason": "t_end",
    },
}  # recorded from main at 5ce469a, see above


@pytest.mark.parametrize("name", SCENES)
def test_split_loop_is_bit_identical_to_the_monolithic_one(name):
    assert _fingerprint(_scene(name)) == REFERENCE[name]


if __name__ == "__main__":
    print(json.dumps({name: _fingerprint(_scene(name)) for name in SCENES}, indent=4))
