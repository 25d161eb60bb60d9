"""Studies with the population balance model: predictions with uncertainty from the kernels' covariance
(:mod:`~labreduce.studies.predict`), parameter sweeps over any flowsheet field (:mod:`~labreduce.studies.sweep`)
and the EXP 1 validation (:mod:`~labreduce.studies.validate`), run on ``dask.distributed``
(:mod:`~labreduce.studies.engine`).

    from labreduce import studies
    res = studies.predict(cfg, kernel_set, samples=200, seed=1)
    print(res.report())

Modules, bottom to top: ``sampling`` (kernel-parameter draws), ``outcomes`` (the numbers kept from one PBM run),
``engine`` (Dask task runner with one retry), ``predict``, ``sweep``, ``validate``.
"""
