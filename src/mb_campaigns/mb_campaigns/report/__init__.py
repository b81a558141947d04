"""The campaign report: the rig's values beside the dissertation's, figures and tables in one HTML page.

reported_values(campaign, results, params) -> rows of rig vs dissertation (values.py)
build_report(run_dir) -> run_dir/report.html with run_dir/figures/*.png (html.py, figures.py, records.py)
"""

from mb_campaigns.report.html import build_report
from mb_campaigns.report.values import DISSERTATION, relative_difference, reported_values

__all__ = ["DISSERTATION", "build_report", "relative_difference", "reported_values"]
