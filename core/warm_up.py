"""Compiling (or loading from Numba's on-disk cache) every solver kernel, as a worker does
before it takes jobs: a kernel compiled inside a job would hold a cancel or a shutdown for as
long as the compile takes, and be counted in the job's timings."""


def warm_up() -> None:
    from core.biped.warm_up import warm_up as warm_up_biped
    from core.ddp.spec import warm_up as warm_up_ddp
    from core.dp.solver import warm_up as warm_up_dp
    from core.pi2.spec import warm_up as warm_up_pi2

    warm_up_dp()     # the DP sweeps of every model
    warm_up_ddp()    # the DDP passes with both models' steps and Jacobians
    warm_up_pi2()    # RABBIT's walk and the PI² update
    warm_up_biped()  # the spring-mass DPs' sweeps and rollouts (the martin2019 recipes)
