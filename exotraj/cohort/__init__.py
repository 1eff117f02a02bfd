"""The cohort runner: every patient x every exercise x every scenario, on Dask, resumable.

``spec`` (patients x protocols x scenarios -> ``Job``s), ``jobs`` (one job: plan once, run
each scenario, check), ``runner`` (the Dask cluster, local or remote, each finished job kept at
once), ``store`` (the cohort's folder), ``table`` (results.csv / results.parquet), ``summary``
(pass rate and its interval, the worst patient, the margin's trend), ``page`` (report.html).
The command is ``exotraj cohort`` (``exotraj.cli.cohort``). Its layer is between ``cli`` and
``plots``: it calls the stages and ``export``.
"""
