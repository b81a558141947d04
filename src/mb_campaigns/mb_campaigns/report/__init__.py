"""The campaign report: the rig's values beside the dissertation's, figures and tables in one HTML page.

reported_values(campaign, results, params) -> rows of rig vs dissertation (values.py; each procedure's own rows)
build_report(run_dir) -> run_dir/report.html with run_dir/figures/*.png (html.py, page.py, figures.py, records.py)
"""

from mb_campaigns.report.html import build_report
from mb_campaigns.report.values import relative_difference, reported_values

__all__ = ["build_report", "relative_difference", "reported_values"]
