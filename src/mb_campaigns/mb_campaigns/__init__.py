"""mb_campaigns: the bench's test procedures through the ROS graph, and their reports.

campaigns/*.yaml  the campaign files (points of each run, presets, quick values)
procedures/       one module per test procedure: its points, results, summary, report section, reported values
api               the campaign API: run_campaign, analyze_recording, summary_rows, available_campaigns
runner            CampaignRunner, RigSession, WarmGraph: campaigns through a graph of the rig's node processes,
                  kept up from one run (and campaign) to the next
graph             starting and stopping node processes as ``ros2 run`` would
cli               ./rig campaign, ./rig demo, ./rig analyze (thin callers of the API)
server            the /run_procedure action server (a thin caller of the API)
replay_analysis   a recording replayed into fresh analysis nodes
report/           report.html: figures and tables of a run folder
"""
