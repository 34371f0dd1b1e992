"""Campaigns: many cases of one problem of any kind on Dask (:mod:`~crabster_plan.campaign.run`), from a campaign
file (:mod:`~crabster_plan.campaign.spec`), one case per task (:mod:`~crabster_plan.campaign.case`), the table of
problem kinds (:mod:`~crabster_plan.campaign.kinds`) and the summary figures (:mod:`~crabster_plan.campaign.plots`)."""
