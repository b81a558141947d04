"""``procedure_server``: the campaigns as a ROS 2 action, ``/run_procedure`` (mb_interfaces/action/RunProcedure).

A goal names a campaign (``./rig campaign`` names), a preset (empty: the campaign's), ``NAME=VALUE`` overrides and
a folder (empty: the ``out_dir`` parameter). The server runs it as ``./rig campaign`` does: its own graph of
rotor_sim, instruments, analyses and recorder processes, in a private ROS domain so that it never drives another
rig on the caller's domain, recorded and reported. Feedback comes as each test point starts; the result carries
results.json as text (the CLI's keys) and the paths of the first recording and of the report.

One goal runs at a time (a second one is rejected while it runs); a running campaign cannot be cancelled (the
request is refused) because stopping its graph half way would leave a run folder without results. A goal that
names an unknown campaign, preset or parameter ends aborted with a message naming it; nothing is run.

Parameters
----------
out_dir : string
    Folder for the run folders when the goal gives none (default ``runs``, relative to the working directory).
quick : bool
    Use the campaign files' short ``quick`` durations (default false).
"""

from __future__ import annotations

import json
import os
import sys
import threading
from pathlib import Path

import rclpy
from mb_interfaces.action import RunProcedure
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node

from mb_rig_common.domains import free_domain
from mb_rig_common.spin import start_and_spin
from mb_sim.params import ParameterError, parse_set_args

from .api import available_campaigns, run_campaign
from .runner import CampaignError, CampaignFailure

ACTION_NAME = "run_procedure"


class ProcedureServer(Node):
    """Serves ``/run_procedure``: one campaign per goal, with feedback per test point."""

    def __init__(self, **kwargs):
        super().__init__("procedure_server", **kwargs)
        self.declare_parameter("out_dir", "runs", ParameterDescriptor(
            description="folder for the run folders when a goal names none"))
        self.declare_parameter("quick", False, ParameterDescriptor(
            description="the campaign files' short durations"))
        self._busy = threading.Lock()
        self._server = ActionServer(self, RunProcedure, ACTION_NAME, execute_callback=self._execute,
                                    goal_callback=self._on_goal, cancel_callback=lambda _: CancelResponse.REJECT,
                                    callback_group=ReentrantCallbackGroup())
        self.get_logger().info(f"serving /{ACTION_NAME}: campaigns {', '.join(available_campaigns())}")

    def _on_goal(self, goal) -> GoalResponse:
        if self._busy.locked():
            self.get_logger().warning(f"goal {goal.campaign!r} rejected: a campaign is running")
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _execute(self, goal_handle):
        goal = goal_handle.request
        result = RunProcedure.Result()
        with self._busy:
            try:
                overrides = parse_set_args(list(goal.overrides))
                out = Path(goal.out_dir or self.get_parameter("out_dir").value)
                # the graph of this goal in a domain of its own, not the caller's
                domain = free_domain(avoid=(int(os.environ.get("ROS_DOMAIN_ID", "0") or 0),))
                env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
                preset = goal.preset or "the campaign's own"
                self.get_logger().info(f"running {goal.campaign!r} (preset {preset}) in ROS domain {domain}")

                def on_point(index, total, label, sim_time_s):
                    feedback = RunProcedure.Feedback()
                    feedback.step_index, feedback.steps_total, feedback.step = index, total, label
                    feedback.progress = (index - 1) / total
                    feedback.sim_time_s = float(sim_time_s)
                    goal_handle.publish_feedback(feedback)

                doc, run_dir = run_campaign(goal.campaign, goal.preset or None, overrides, out,
                                            bool(self.get_parameter("quick").value), env=env,
                                            say=lambda text: self.get_logger().info(text), on_point=on_point)
            except (ParameterError, CampaignError, CampaignFailure, OSError) as error:
                result.success = False
                result.message = f"{goal.campaign}: {error}"
                self.get_logger().error(result.message)
                goal_handle.abort()
                return result
        result.success = True
        result.message = (f"{doc['campaign']} on {doc['preset']}: {run_dir}, {doc['wall_s']:.0f} s, "
                          f"dropped samples {doc['dropped_samples']}")
        result.results_json = json.dumps(doc)
        result.recording = doc.get("recording") or ""
        result.report = doc.get("report") or ""
        self.get_logger().info(result.message)
        goal_handle.succeed()
        return result


def main(args: list[str] | None = None) -> int:
    """Serve until Ctrl-C; a goal runs in one thread while feedback and new requests are answered in another."""
    rclpy.init(args=sys.argv if args is None else args)
    return start_and_spin([ProcedureServer], executor=MultiThreadedExecutor(num_threads=2))


if __name__ == "__main__":
    sys.exit(main())
