"""Experiment campaigns: many simulated picks, compared across placement approaches.

A campaign is a :class:`~base_placement.campaign.spec.CampaignSpec` (scenario, approaches, cells
or scenes, trials, seeds and the simulation's settings). :func:`~base_placement.campaign.runner.run_campaign`
runs every trial through the one simulated pipeline (:func:`base_placement.sim.workflow.run_demo`),
appends each finished trial to ``results.jsonl`` (fsynced), resumes an interrupted run, runs
trials in parallel processes or as Ray tasks, and writes ``summary.json``, ``table.md`` and
``heatmap.png``. Seeds derive from the campaign's settings and the trial's identity alone
(:mod:`~base_placement.campaign.seeds`), so results do not depend on workers, engine or order.
"""
