"""RRO for U = 0.1, 0.2, 0.3 e-5 kg m at 3000 rpm (Fig. 2-15): about proportional to U.

``results.runout`` holds one value per unbalance with ``U_kg_m`` beside them (:class:`.sweeps.Sweep`).
"""

from __future__ import annotations

from mb_campaigns.procedures.sweeps import Sweep

#: RRO [um pk-pk] against unbalance [kg m] at 3000 rpm (Fig. 2-15).
RRO_BY_UNBALANCE = ((1.0e-6, 40.2), (2.0e-6, 87.4), (3.0e-6, 134.0))

SWEEP = Sweep(swept="U_kg_m", values_key="U_kg_m", title="Runout against unbalance", xlabel="unbalance U [kg m]",
              figure_title="RRO against unbalance (3000 rpm)", source="Fig. 2-15", reference=RRO_BY_UNBALANCE,
              anchor="unbalance-sweep", at=lambda u: f"U = {u:g} kg m", quantity=lambda at: f"RRO at {at} (3000 rpm)",
              note=lambda point, params: f"rig: at {point.get('speed_rpm', '?')} rpm")

POINTS, results, summary_rows, report, reported_values = SWEEP.procedure()
