<?xml version="1.0" encoding="UTF-8"?>
<!--
  OperationSignals: the operation signals of an MSDS scenario as an FMU (see
  operation_signals.c): the rotor speeds (constant or a linear run-up) and the static
  load switched on by a half-cosine ramp. FMI 2.0 Co-Simulation, no inputs, plain C,
  built with gcc by fmus/example_fmus.py (build_operation_signals). The guid must equal
  SIGNALS_GUID in operation_signals.c. The variable index (1-based, used by
  ModelStructure) is the value reference + 1.
-->
<fmiModelDescription
    fmiVersion="2.0"
    modelName="OperationSignals"
    guid="{5f0276b9-f997-4dd4-8c60-49e582cc538b}"
    description="Operation signals of the magnetically suspended dual rotor: inner-rotor speed omega_inner (constant omega_inner_0, or a linear run-up to run_up_to from run_up_start over run_up_time), outer-rotor speed omega_outer = speed_ratio * omega_inner, and the static disk load load_force = load_magnitude times a half-cosine ramp from load_start over load_ramp_time. After fmi2DoStep(t, h) the outputs are the signals at t + h (on the grid t0 + k h), after initialisation at t0. Native code, no run-time dependency."
    author="MSDS project"
    version="1.0"
    license="MIT"
    generationTool="hand-written C (fmus/examples/operation_signals), gcc"
    generationDateAndTime="2026-01-01T00:00:00Z"
    variableNamingConvention="flat"
    numberOfEventIndicators="0">
  <CoSimulation
      modelIdentifier="OperationSignals"
      needsExecutionTool="false"
      canHandleVariableCommunicationStepSize="true"
      canInterpolateInputs="false"
      maxOutputDerivativeOrder="0"
      canRunAsynchronuously="false"
      canBeInstantiatedOnlyOncePerProcess="false"
      canNotUseMemoryManagementFunctions="false"
      canGetAndSetFMUstate="false"
      canSerializeFMUstate="false"
      providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="1"><BaseUnit/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Errors: a bad parameter, a refused call (always logged)"/>
    <Category name="logEvents" description="Information: instantiation, initialisation, reset"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="0.01" stepSize="0.0001"/>
  <!-- index 1-3 (value references 0-2): the outputs; index 4-12 (3-11): the parameters,
       fixed: set them before fmi2ExitInitializationMode. -->
  <ModelVariables>
    <ScalarVariable name="omega_inner" valueReference="0" causality="output"
        variability="continuous" initial="calculated"
        description="Inner-rotor speed (signed), at the end of the last step">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="omega_outer" valueReference="1" causality="output"
        variability="continuous" initial="calculated"
        description="Outer-rotor speed = speed_ratio * omega_inner">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="load_force" valueReference="2" causality="output"
        variability="continuous" initial="calculated"
        description="Magnitude of the static disk load = load_magnitude * half-cosine ramp">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="omega_inner_0" valueReference="3" causality="parameter"
        variability="fixed" initial="exact"
        description="Inner-rotor speed (rad/s): constant, or before the run-up">
      <Real unit="rad/s" start="200.0"/>
    </ScalarVariable>
    <ScalarVariable name="speed_ratio" valueReference="4" causality="parameter"
        variability="fixed" initial="exact"
        description="Speed ratio r_s = omega_outer / omega_inner (-)">
      <Real unit="1" start="1.2"/>
    </ScalarVariable>
    <ScalarVariable name="run_up" valueReference="5" causality="parameter"
        variability="fixed" initial="exact"
        description="true: omega_inner runs up linearly from omega_inner_0 to run_up_to">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="run_up_to" valueReference="6" causality="parameter"
        variability="fixed" initial="exact"
        description="Inner-rotor speed at the end of the run-up (rad/s)">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="run_up_start" valueReference="7" causality="parameter"
        variability="fixed" initial="exact"
        description="Start of the run-up (s)">
      <Real unit="s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="run_up_time" valueReference="8" causality="parameter"
        variability="fixed" initial="exact"
        description="Duration of the run-up (s), &gt; 0 when run_up is true">
      <Real unit="s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="load_magnitude" valueReference="9" causality="parameter"
        variability="fixed" initial="exact"
        description="Static load on the loaded disk once ramped up (N), &gt;= 0">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="load_start" valueReference="10" causality="parameter"
        variability="fixed" initial="exact"
        description="Start of the load ramp (s)">
      <Real unit="s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="load_ramp_time" valueReference="11" causality="parameter"
        variability="fixed" initial="exact"
        description="Duration of the half-cosine load ramp (s), &gt;= 0; 0 = a step">
      <Real unit="s" start="0.2"/>
    </ScalarVariable>
  </ModelVariables>
  <!-- Outputs depend on time and the parameters only (no inputs). -->
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1" dependencies="4 6 7 8 9"/>
      <Unknown index="2" dependencies="4 5 6 7 8 9"/>
      <Unknown index="3" dependencies="10 11 12"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
