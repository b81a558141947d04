"""``procedure_server``: the campaigns as a ROS 2 action, ``/run_procedure`` (mb_interfaces/action/RunProcedure).

A goal names a campaign (``./rig campaign`` names), a preset (empty: the campaign's), ``NAME=VALUE`` overrides and
a folder (empty: the ``out_dir`` parameter). The server runs it as ``./rig campaign`` does, on a graph of rotor_sim,
instruments, analyses and recorder processes in a private ROS domain (so that it never drives another rig on the
caller's domain), recorded and reported. The graph stays up from one goal to the next (a warm graph,
:class:`mb_campaigns.runner.WarmGraph`): the next goal starts on its processes, with the results it would have on a
graph of its own. Feedback comes as each test point starts; the result carries
results.json as text (the CLI's keys) and the paths of the first recording and of the report.

One goal runs at a time (a second one is rejected while it runs). A goal is untrusted input: it names a campaign
by name only (not a file), its folder is a sub-folder of ``out_dir`` at most (an absolute path or one that climbs
out with ``..`` is refused), and its cost is bounded before anything starts (the simulated seconds of its points
and the RK4 steps they take at the goal's ``dt``, against ``max_goal_sim_s`` and ``max_goal_steps``). A goal
that breaks one of these, or names an unknown preset or parameter, ends aborted with a message naming it;
nothing is run. A running goal can be cancelled: its graph stops cleanly, the recording is closed, and the result
carries results.json with the points measured so far (``"complete": false``).

Parameters
----------
out_dir : string
    Folder for the run folders when the goal gives none (default ``runs``, relative to the working directory).
quick : bool
    Use the campaign files' short ``quick`` durations (default false).
max_goal_sim_s : float
    Most simulated seconds one goal may ask for (default 600).
max_goal_steps : float
    Most RK4 steps one goal may ask for (default 1e8: about half an hour of the graph at dt = 1e-6 s).
"""

from __future__ import annotations

import json
import math
import os
import sys
import threading
import time
from pathlib import Path

from mb_interfaces.action import RunProcedure
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node

from mb_rig_common.domains import DomainBusy, free_domain
from mb_rig_common.ros_params import descriptor
from mb_rig_common.spin import init, start_and_spin, stop_requested
from mb_sim.params import ParameterError, parse_set_args

from .api import available_campaigns, campaign_cost, run_campaign
from .runner import CampaignError, CampaignFailure, CampaignInterrupted, WarmGraph

ACTION_NAME = "run_procedure"
#: Why a goal ends when the server gets SIGINT or SIGTERM while it runs: its graph stops cleanly, the points so far
#: are kept, and the goal is aborted with them.
STOPPING = "the server is stopping"
#: How long the server goes on spinning after a goal ended on a stop signal, for its result to be sent [s].
RESULT_SEND_S = 0.5


class ProcedureServer(Node):
    """Serves ``/run_procedure``: one campaign per goal, with feedback per test point."""

    def __init__(self, **kwargs):
        super().__init__("procedure_server", **kwargs)
        self.declare_parameter("out_dir", "runs", ParameterDescriptor(
            description="folder for the run folders when a goal names none"))
        self.declare_parameter("quick", False, ParameterDescriptor(
            description="the campaign files' short durations"))
        self.declare_parameter("max_goal_sim_s", 600.0, descriptor(
            "most simulated seconds one goal may ask for [s]", 1.0, 1e6))
        self.declare_parameter("max_goal_steps", 1e8, descriptor("most RK4 steps one goal may ask for [-]", 1e3, 1e12))
        self._busy = threading.Lock()
        self._goal_ended_at = -math.inf  # [steady s]
        self._graph: WarmGraph | None = None  # the graph the goals run on, kept up from one goal to the next
        self._server = ActionServer(self, RunProcedure, ACTION_NAME, execute_callback=self._execute,
                                    goal_callback=self._on_goal, cancel_callback=lambda _: CancelResponse.ACCEPT,
                                    callback_group=ReentrantCallbackGroup())
        self.get_logger().info(f"serving /{ACTION_NAME}: campaigns {', '.join(available_campaigns())}")

    def _on_goal(self, goal) -> GoalResponse:
        if stop_requested():
            self.get_logger().warning(f"goal {goal.campaign!r} rejected: {STOPPING}")
            return GoalResponse.REJECT
        if self._busy.locked():
            self.get_logger().warning(f"goal {goal.campaign!r} rejected: a campaign is running")
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _execute(self, goal_handle):
        self._goal_ended_at = math.inf  # running (finishing() holds from here)
        try:
            return self._run_goal(goal_handle)
        finally:
            self._goal_ended_at = time.monotonic()

    def _run_goal(self, goal_handle):
        goal = goal_handle.request
        result = RunProcedure.Result()
        with self._busy:
            try:
                overrides = parse_set_args(list(goal.overrides))
                out = self._out_dir(goal.out_dir)
                self._check_cost(goal, overrides)
                graph = self._warm_graph()
                env, domain = graph.env, graph.env["ROS_DOMAIN_ID"]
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
                                            say=lambda text: self.get_logger().info(text), on_point=on_point,
                                            stop_requested=lambda: "cancelled" if goal_handle.is_cancel_requested
                                            else STOPPING if stop_requested() else None, graph=graph)
            except CampaignInterrupted as interrupted:
                kept = getattr(interrupted, "doc", None)
                result.success = False
                result.message = (f"{goal.campaign}: {interrupted.reason}; the graph stopped, "
                                  f"{kept['points_done'] if kept else 0} points kept")
                result.results_json = json.dumps(kept) if kept else ""
                result.recording = (kept or {}).get("recording") or ""
                self.get_logger().info(result.message)
                if interrupted.reason == STOPPING:
                    goal_handle.abort()
                else:
                    goal_handle.canceled()
                return result
            except (ParameterError, CampaignError, CampaignFailure, DomainBusy, OSError) as error:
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


    def _warm_graph(self) -> WarmGraph:
        """The graph of the goals, in a ROS domain of its own (not the caller's): the last goal's, if it is up.

        A goal that failed or was cancelled stopped it; the next one then starts a new one, in a new domain.
        """
        if self._graph is None or self._graph.session is None:
            domain = free_domain(avoid=(int(os.environ.get("ROS_DOMAIN_ID", "0") or 0),))
            self._graph = WarmGraph(self._out_dir(""), dict(os.environ, ROS_DOMAIN_ID=str(domain)))
        return self._graph

    def finishing(self) -> bool:
        """Whether a goal runs or ended less than :data:`RESULT_SEND_S` ago (its result still to be sent).

        After a stop signal ``mb_rig_common.spin`` spins on while this holds: the goal sees :data:`STOPPING` and
        stops its graph, and the executor sends its result.
        """
        return time.monotonic() - self._goal_ended_at < RESULT_SEND_S

    def destroy_node(self):
        if self._busy.locked():
            self.get_logger().warning("a goal still runs: its graph is closed under it")
        if self._graph is not None:
            self._graph.close()
        return super().destroy_node()

    def _out_dir(self, requested: str) -> Path:
        """The goal's folder: the server's ``out_dir``, or a sub-folder of it (CampaignError otherwise)."""
        base = Path(self.get_parameter("out_dir").value).resolve()
        if not requested:
            return base
        path = Path(requested)
        if path.is_absolute() or ".." in path.parts:
            raise CampaignError(f"out_dir = {requested!r}: a goal names a sub-folder of the server's out_dir "
                                f"({base}), not an absolute path or one that climbs out with '..'")
        resolved = (base / path).resolve()
        if not resolved.is_relative_to(base):  # a link inside out_dir that leads out
            raise CampaignError(f"out_dir = {requested!r} leads out of the server's out_dir ({base})")
        return resolved

    def _check_cost(self, goal, overrides: dict) -> None:
        """Refuse a goal whose campaign is not one of the server's (by name) or would cost too much."""
        if goal.campaign not in available_campaigns():
            raise CampaignError(f"campaign = {goal.campaign!r}: a goal names one of the server's campaigns: "
                                f"{', '.join(available_campaigns())}")
        sim_s, steps = campaign_cost(goal.campaign, goal.preset or None, overrides,
                                     bool(self.get_parameter("quick").value))
        for value, limit, what in ((sim_s, self.get_parameter("max_goal_sim_s").value, "simulated seconds"),
                                   (steps, self.get_parameter("max_goal_steps").value, "RK4 steps")):
            if value > limit:
                raise CampaignError(f"{goal.campaign} with {list(goal.overrides)} asks for {value:.3g} {what}; a "
                                    f"goal may ask for {limit:.3g} (the server's max_goal_* parameters)")


def main(args: list[str] | None = None) -> int:
    """Serve until Ctrl-C; a goal runs in one thread while feedback and new requests are answered in another."""
    init(sys.argv if args is None else args)
    return start_and_spin([ProcedureServer], executor=MultiThreadedExecutor(num_threads=2))


if __name__ == "__main__":
    sys.exit(main())
