"""A Model-Exchange driver on fmpy's own parts (FMU2Model and its CVode wrapper,
fmpy.sundials.CVodeSolver) for inputs given as functions of time.

fmpy's `simulate_fmu` applies time-varying inputs only in CVode's root function and at the
output points, so between those the right-hand side sees an input held from another time:
with a stiff contact (the elastic track's Hertz spring) CVode then fails ("mxstep steps taken
before reaching tout") or crawls. Here the inputs are set at every evaluation of the
right-hand side, through the solver's `set_time` callback, so the ODE the solver integrates is
exactly the FMU's with these inputs."""
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model
from fmpy.sundials import CVodeSolver


class NoInput:
    """fmpy's solver wants an input object; the inputs are set in `set_time` instead."""

    def apply(self, *args, **kwargs):
        pass

    def nextEvent(self, time):
        return float("inf")


def simulate_me(fmu_path, start_values, inputs, t_end, output, dt=1e-3, rtol=1e-8, model="RailVehicle"):
    """Integrates the FMU's ODE with CVode from its initial state; `inputs(t)` returns
    {name: value} for the inputs at time t. Returns (times, {output name: array})."""
    md = read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Model(guid=md.guid, unzipDirectory=extract(fmu_path), modelIdentifier=model, instanceName="me")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    ints = {k: v for k, v in start_values.items() if isinstance(v, int)}
    reals = {k: v for k, v in start_values.items() if not isinstance(v, int)}
    if ints:
        fmu.setInteger([vr[k] for k in ints], list(ints.values()))
    if reals:
        fmu.setReal([vr[k] for k in reals], list(reals.values()))
    names = list(inputs(0.0).keys())
    in_vrs = [vr[n] for n in names]

    def set_inputs(t):
        u = inputs(t)
        fmu.setReal(in_vrs, [u[n] for n in names])

    fmu.enterInitializationMode()
    set_inputs(0.0)
    fmu.exitInitializationMode()
    more = True
    while more:
        more = fmu.newDiscreteStates()[0]
    fmu.enterContinuousTimeMode()

    def set_time(t):
        fmu.setTime(t)
        set_inputs(t)

    solver = CVodeSolver(
        nx=md.numberOfContinuousStates,
        nz=md.numberOfEventIndicators,
        get_x=fmu.getContinuousStates,
        set_x=fmu.setContinuousStates,
        get_dx=fmu.getDerivatives,
        get_z=fmu.getEventIndicators,
        get_nominals=fmu.getNominalsOfContinuousStates,
        set_time=set_time,
        input=NoInput(),
        startTime=0.0,
        maxStep=dt,
        relativeTolerance=rtol,
        maxNumSteps=100000,
    )
    out_vrs = [vr[n] for n in output]
    n = int(round(t_end / dt))
    times = np.arange(n + 1) * dt
    ys = np.zeros((n + 1, len(output)))
    ys[0] = fmu.getReal(out_vrs)
    t = 0.0
    for k in range(1, n + 1):
        target = times[k]
        while t < target - 1e-12:
            event, _, t = solver.step(t, target)
            set_time(t)
            if event:
                fmu.enterEventMode()
                more = True
                while more:
                    more = fmu.newDiscreteStates()[0]
                fmu.enterContinuousTimeMode()
                solver.reset(t)
        ys[k] = fmu.getReal(out_vrs)
    fmu.terminate()
    fmu.freeInstance()
    return times, {name: ys[:, i] for i, name in enumerate(output)}
