<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="EhaDemand"
  instantiationToken="{c2f5f7fa-51dd-7082-9284-49acd026222e}"
  description="Position demand of the two cylinders: the paper&apos;s case 1 or 2 (Guo et al., ISA Transactions 2017, Section 4.2) or a table from the FMU&apos;s resources"
  author="eha contributors"
  version="0.1.0"
  copyright="eha contributors"
  license="MIT OR Apache-2.0"
  generationTool="eha 0.1.0 (Rust FMI 2.0/3.0 layer)"
  variableNamingConvention="structured">
  <CoSimulation
    modelIdentifier="EhaDemand"
    needsExecutionTool="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"
    providesDirectionalDerivatives="false"
    providesAdjointDerivatives="false"
    providesPerElementDependencies="false"
    maxOutputDerivativeOrder="0"
    providesIntermediateUpdate="false"
    mightReturnEarlyFromDoStep="false"
    canReturnEarlyAfterIntermediateUpdate="false"
    hasEventMode="false"
    providesEvaluateDiscreteStates="false"
    canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/></Unit>
    <Unit name="V"><BaseUnit kg="1" m="2" s="-3" A="-1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="Position" quantity="Length" unit="m"/>
    <Float64Type name="Velocity" quantity="Velocity" unit="m/s"/>
    <Float64Type name="Acceleration" quantity="Acceleration" unit="m/s2"/>
    <Float64Type name="Pressure" quantity="Pressure" unit="Pa"/>
    <Float64Type name="Voltage" quantity="ElectricPotential" unit="V"/>
    <Float64Type name="Force" quantity="Force" unit="N"/>
    <Float64Type name="Angle" quantity="Angle" unit="rad"/>
    <EnumerationType name="DemandSource" description="where the demand comes from">
      <Item name="case1" value="1" description="the paper&apos;s case 1: y1 = L/2 sin(0.5 pi t), y2 = L/2 sin(pi t)"/>
      <Item name="case2" value="2" description="the paper&apos;s case 2: y1 = L/2 sin(1.6 pi t), y2 = L/2 sin(2 pi t)"/>
      <Item name="table" value="3" description="the table resources/demand.csv (time, y1_ref, y2_ref), linearly interpolated"/>
    </EnumerationType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Warnings: the call returned fmi3Warning (e.g. a design condition not met)"/>
    <Category name="logStatusDiscard" description="A communication step was discarded (fmi3Discard)"/>
    <Category name="logStatusError" description="Errors: the call returned fmi3Error (always reported)"/>
    <Category name="logStatusFatal" description="Fatal errors: the call returned fmi3Fatal (always reported)"/>
    <Category name="logCalls" description="Trace of every FMI function call with its arguments"/>
    <Category name="logAll" description="All of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="1e-4"/>
  <ModelVariables>
    <Float64
      name="time"
      valueReference="2147483647"
      description="Simulation time (s): the independent variable"
      causality="independent"
      variability="continuous"
      unit="s"/>
    <Float64
      name="y1_ref"
      valueReference="0"
      description="Demanded position of cylinder 1 from mid-stroke (m)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Position"
      unit="m"/>
    <Float64
      name="y2_ref"
      valueReference="1"
      description="Demanded position of cylinder 2 from mid-stroke (m)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Position"
      unit="m"/>
    <Float64
      name="y1_ref_der"
      valueReference="2"
      description="Demanded velocity of cylinder 1 (m/s)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Velocity"
      unit="m/s"/>
    <Float64
      name="y2_ref_der"
      valueReference="3"
      description="Demanded velocity of cylinder 2 (m/s)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Velocity"
      unit="m/s"/>
    <Float64
      name="y1_ref_der2"
      valueReference="4"
      description="Demanded acceleration of cylinder 1 (m/s2)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Acceleration"
      unit="m/s2"/>
    <Float64
      name="y2_ref_der2"
      valueReference="5"
      description="Demanded acceleration of cylinder 2 (m/s2)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Acceleration"
      unit="m/s2"/>
    <Enumeration
      name="source"
      valueReference="6"
      description="Demand: 1 case1, 2 case2 (the paper&apos;s sinusoids, Section 4.2), 3 table (resources/demand.csv)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      declaredType="DemandSource"
      start="1"/>
    <Float64
      name="stroke"
      valueReference="7"
      description="Stroke L_max of the paper&apos;s cases: the sinusoids&apos; peak-to-peak amplitude (m; Table 1: 0.058)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m"
      min="1e-3"
      max="1"
      start="0.058"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="0" dependencies=""/>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <InitialUnknown valueReference="0"/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="2"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
  </ModelStructure>
</fmiModelDescription>
