"""A Model-Exchange driver on fmpy's own parts (FMU2Model and its CVode wrapper,
fmpy.sundials.CVodeSolver) for inputs given as functions of time.

fmpy's `simulate_fmu` applies time-varying inputs only in CVode's root function and at the
output points, so between those the right-hand side sees an input held from another time:
with a stiff contact (the elastic track's Hertz spring) CVode then fails ("mxstep steps taken
before reaching tout") or crawls. Here the inputs are set at every evaluation of the
right-hand side, through the solver's `set_time` callback, so the ODE the solver integrates is
exactly the FMU's with these inputs.

It drives either edition: FMI 2.0 (FMU2Model) or FMI 3.0 (FMU3Model), where the inputs
`eta[j]` are elements of the array `eta` and the Integer parameters are enumerations set with
fmi3SetInt64; the same solver calls are made for both."""
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model
from fmpy.fmi3 import FMU3Model
from fmpy.sundials import CVodeSolver


class Edition:
    """The calls the driver makes, for an FMI 2.0 or an FMI 3.0 ME instance; variables are
    named as in FMI 2.0 (`eta[2]`), and an FMI 3.0 array element is found in its array."""

    def __init__(self, fmu_path, model):
        md = read_model_description(fmu_path)
        self.md = md
        self.v3 = md.fmiVersion.startswith("3")
        unzip = extract(fmu_path)
        if self.v3:
            self.fmu = FMU3Model(
                guid=md.guid, unzipDirectory=unzip, modelIdentifier=model, instanceName="me"
            )
        else:
            self.fmu = FMU2Model(
                guid=md.guid, unzipDirectory=unzip, modelIdentifier=model, instanceName="me"
            )
        self.fmu.instantiate()
        # name → (value reference, element index or None, array length)
        self.where = {}
        for v in md.modelVariables:
            n = int(v.dimensions[0].start) if self.v3 and v.dimensions else None
            if n is None:
                self.where[v.name] = (v.valueReference, None, 1)
            else:
                for j in range(n):
                    self.where[f"{v.name}[{j + 1}]"] = (v.valueReference, j, n)
        if self.v3:
            self.nx = self.fmu.getNumberOfContinuousStates()
            self.nz = self.fmu.getNumberOfEventIndicators()
        else:
            self.nx, self.nz = md.numberOfContinuousStates, md.numberOfEventIndicators

    def set_ints(self, values):
        if not values:
            return
        vrs = [self.where[k][0] for k in values]
        if self.v3:
            self.fmu.setInt64(vrs, list(values.values()))
        else:
            self.fmu.setInteger(vrs, list(values.values()))

    def plan(self, names):
        """Value references and the order of the values for setting/getting `names`."""
        if not self.v3:
            return [self.where[n][0] for n in names], None
        arrays = []
        for n in names:
            vr, j, size = self.where[n]
            if vr not in [a[0] for a in arrays]:
                arrays.append((vr, size))
        offset, pos = {}, 0
        for vr, size in arrays:
            offset[vr] = pos
            pos += size
        index = [offset[self.where[n][0]] + (self.where[n][1] or 0) for n in names]
        return [vr for vr, _ in arrays], (index, pos)

    def set_reals(self, plan, values):
        vrs, layout = plan
        if layout is None:
            self.fmu.setReal(vrs, values)
            return
        index, size = layout
        full = self.fmu.getFloat64(vrs, size) if len(index) != size else [0.0] * size
        full = list(full)
        for i, x in zip(index, values):
            full[i] = x
        self.fmu.setFloat64(vrs, full)

    def get_reals(self, plan):
        vrs, layout = plan
        if layout is None:
            return self.fmu.getReal(vrs)
        index, size = layout
        full = self.fmu.getFloat64(vrs, size)
        return [full[i] for i in index]

    def enter_initialization_mode(self):
        if self.v3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()

    def event_iteration(self):
        more = True
        while more:
            more = (self.fmu.updateDiscreteStates() if self.v3 else self.fmu.newDiscreteStates())[0]

    def get_dx(self, *args):
        if self.v3:
            return self.fmu.getContinuousStateDerivatives(*args)
        return self.fmu.getDerivatives(*args)


class NoInput:
    """fmpy's solver wants an input object; the inputs are set in `set_time` instead."""

    def apply(self, *args, **kwargs):
        pass

    def nextEvent(self, time):
        return float("inf")


def simulate_me(fmu_path, start_values, inputs, t_end, output, dt=1e-3, rtol=1e-8, model="RailVehicle"):
    """Integrates the FMU's ODE with CVode from its initial state; `inputs(t)` returns
    {name: value} for the inputs at time t. Returns (times, {output name: array})."""
    ed = Edition(fmu_path, model)
    fmu = ed.fmu
    ints = {k: v for k, v in start_values.items() if isinstance(v, int)}
    reals = {k: v for k, v in start_values.items() if not isinstance(v, int)}
    ed.set_ints(ints)
    if reals:
        ed.set_reals(ed.plan(list(reals)), list(reals.values()))
    names = list(inputs(0.0).keys())
    in_plan = ed.plan(names)

    def set_inputs(t):
        u = inputs(t)
        ed.set_reals(in_plan, [u[n] for n in names])

    ed.enter_initialization_mode()
    set_inputs(0.0)
    fmu.exitInitializationMode()
    ed.event_iteration()
    fmu.enterContinuousTimeMode()

    def set_time(t):
        fmu.setTime(t)
        set_inputs(t)

    solver = CVodeSolver(
        nx=ed.nx,
        nz=ed.nz,
        get_x=fmu.getContinuousStates,
        set_x=fmu.setContinuousStates,
        get_dx=ed.get_dx,
        get_z=fmu.getEventIndicators,
        get_nominals=fmu.getNominalsOfContinuousStates,
        set_time=set_time,
        input=NoInput(),
        startTime=0.0,
        maxStep=dt,
        relativeTolerance=rtol,
        maxNumSteps=100000,
    )
    out_plan = ed.plan(output)
    n = int(round(t_end / dt))
    times = np.arange(n + 1) * dt
    ys = np.zeros((n + 1, len(output)))
    ys[0] = ed.get_reals(out_plan)
    t = 0.0
    for k in range(1, n + 1):
        target = times[k]
        while t < target - 1e-12:
            event, _, t = solver.step(t, target)
            set_time(t)
            if event:
                fmu.enterEventMode()
                ed.event_iteration()
                fmu.enterContinuousTimeMode()
                solver.reset(t)
        ys[k] = ed.get_reals(out_plan)
    fmu.terminate()
    fmu.freeInstance()
    return times, {name: ys[:, i] for i, name in enumerate(output)}
