"""How the GUI writes each design parameter: its symbol and its unit (one table for every message)."""

from __future__ import annotations

__all__ = ["SYMBOLS", "UNITS"]

#: The symbol of each control in the GUI's own text.
SYMBOLS: dict[str, str] = {
    "z0": "z₀", "z_d": "z_d", "v_m": "v_m", "t_mx": "t_mx", "T_f": "T_f", "delta_1": "δ₁", "hops": "hops",
}  # fmt: skip

#: The unit of each control ("×T_s": t_mx is a fraction of the support period).
UNITS: dict[str, str] = {"z0": "m", "z_d": "m", "v_m": "m/s", "t_mx": "×T_s", "T_f": "s", "delta_1": "Hz", "hops": ""}
