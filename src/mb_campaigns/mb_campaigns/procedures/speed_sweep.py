"""RRO at 3000, 4500 and 6000 rpm (Fig. 2-13): it falls with speed (gyroscopic effect).

``results.runout`` holds one value per speed with ``speeds_rpm`` beside them (:class:`.sweeps.Sweep`).
"""

from __future__ import annotations

from mb_campaigns.procedures.sweeps import Sweep

#: RRO [um pk-pk] against speed [rpm] at the default unbalance (Fig. 2-13).
RRO_BY_SPEED = ((3000.0, 64.0), (4500.0, 51.0), (6000.0, 47.0))

SWEEP = Sweep(swept="speed_rpm", values_key="speeds_rpm", title="Runout against speed", xlabel="spin speed [rpm]",
              figure_title="RRO against speed", source="Fig. 2-13", reference=RRO_BY_SPEED, anchor="speed-sweep",
              at=lambda speed: f"{speed:g} rpm", quantity=lambda at: f"RRO at {at}",
              note=lambda point, params: f"rig: U = {params.get('U', '?')} kg m", bode=True)

POINTS, results, summary_rows, report, reported_values = SWEEP.procedure()
