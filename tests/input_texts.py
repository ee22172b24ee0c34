"""Valid specimen and parameter-set tables for the malformed-input tests to break one key at a time
(tests/test_input_validation.py, tests/test_bad_input.py)."""

SPEC = {"name": '"probe"', "shape": '"cylinder"', "diameter_mm": "10.0", "height_mm": "20.0", "d_min_mm": "1.50",
        "d_max_mm": "2.49", "porosity": "0.35", "seed": "1"}
A1 = {"E_tension_GPa": "50.0", "E_compression_GPa": "50.0", "eta": "0.25", "sigma_t_MPa": "33.5",
      "tau_MPa": "43.5", "mu": "0.3"}


def toml(table, base, **edits):
    """A TOML table ``[table]`` from ``base`` with keys replaced (value) or removed (None)."""
    values = {**base, **edits}
    return f"[{table}]\n" + "".join(f"{k} = {v}\n" for k, v in values.items() if v is not None)
