<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="EhaDemand"
  guid="{c2f5f7fa-51dd-7082-9284-49acd026222e}"
  description="Position demand of the two cylinders: the paper&apos;s case 1 or 2 (Guo et al., ISA Transactions 2017, Section 4.2) or a table from the FMU&apos;s resources"
  author="eha contributors"
  version="0.1.0"
  copyright="eha contributors"
  license="MIT OR Apache-2.0"
  generationTool="eha 0.1.0 (Rust FMI 2.0 layer)"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="EhaDemand"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/></Unit>
    <Unit name="V"><BaseUnit kg="1" m="2" s="-3" A="-1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Position">
      <Real quantity="Length" unit="m"/>
    </SimpleType>
    <SimpleType name="Velocity">
      <Real quantity="Velocity" unit="m/s"/>
    </SimpleType>
    <SimpleType name="Acceleration">
      <Real quantity="Acceleration" unit="m/s2"/>
    </SimpleType>
    <SimpleType name="Pressure">
      <Real quantity="Pressure" unit="Pa"/>
    </SimpleType>
    <SimpleType name="Voltage">
      <Real quantity="ElectricPotential" unit="V"/>
    </SimpleType>
    <SimpleType name="Force">
      <Real quantity="Force" unit="N"/>
    </SimpleType>
    <SimpleType name="Angle">
      <Real quantity="Angle" unit="rad"/>
    </SimpleType>
    <SimpleType name="DemandSource" description="where the demand comes from">
      <Enumeration>
        <Item name="case1" value="1" description="the paper&apos;s case 1: y1 = L/2 sin(0.5 pi t), y2 = L/2 sin(pi t)"/>
        <Item name="case2" value="2" description="the paper&apos;s case 2: y1 = L/2 sin(1.6 pi t), y2 = L/2 sin(2 pi t)"/>
        <Item name="table" value="3" description="the table resources/demand.csv (time, y1_ref, y2_ref), linearly interpolated"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Warnings: the call returned fmi2Warning (e.g. a design condition not met)"/>
    <Category name="logStatusDiscard" description="A communication step was discarded (fmi2Discard)"/>
    <Category name="logStatusError" description="Errors: the call returned fmi2Error (always reported)"/>
    <Category name="logStatusFatal" description="Fatal errors: the call returned fmi2Fatal (always reported)"/>
    <Category name="logCalls" description="Trace of every FMI function call with its arguments"/>
    <Category name="logAll" description="All of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="1e-4"/>
  <ModelVariables>
    <!-- index="1" -->
    <ScalarVariable
      name="y1_ref"
      valueReference="0"
      description="Demanded position of cylinder 1 from mid-stroke (m)"
      causality="output"
      variability="continuous"
      initial="calculated">
      <Real declaredType="Position" unit="m"/>
    </ScalarVariable>
    <!-- index="2" -->
    <ScalarVariable
      name="y2_ref"
      valueReference="1"
      description="Demanded position of cylinder 2 from mid-stroke (m)"
      causality="output"
      variability="continuous"
      initial="calculated">
      <Real declaredType="Position" unit="m"/>
    </ScalarVariable>
    <!-- index="3" -->
    <ScalarVariable
      name="y1_ref_der"
      valueReference="2"
      description="Demanded velocity of cylinder 1 (m/s)"
      causality="output"
      variability="continuous"
      initial="calculated">
      <Real declaredType="Velocity" unit="m/s"/>
    </ScalarVariable>
    <!-- index="4" -->
    <ScalarVariable
      name="y2_ref_der"
      valueReference="3"
      description="Demanded velocity of cylinder 2 (m/s)"
      causality="output"
      variability="continuous"
      initial="calculated">
      <Real declaredType="Velocity" unit="m/s"/>
    </ScalarVariable>
    <!-- index="5" -->
    <ScalarVariable
      name="y1_ref_der2"
      valueReference="4"
      description="Demanded acceleration of cylinder 1 (m/s2)"
      causality="output"
      variability="continuous"
      initial="calculated">
      <Real declaredType="Acceleration" unit="m/s2"/>
    </ScalarVariable>
    <!-- index="6" -->
    <ScalarVariable
      name="y2_ref_der2"
      valueReference="5"
      description="Demanded acceleration of cylinder 2 (m/s2)"
      causality="output"
      variability="continuous"
      initial="calculated">
      <Real declaredType="Acceleration" unit="m/s2"/>
    </ScalarVariable>
    <!-- index="7" -->
    <ScalarVariable
      name="source"
      valueReference="6"
      description="Demand: 1 case1, 2 case2 (the paper&apos;s sinusoids, Section 4.2), 3 table (resources/demand.csv)"
      causality="parameter"
      variability="fixed"
      initial="exact">
      <Enumeration declaredType="DemandSource" start="1"/>
    </ScalarVariable>
    <!-- index="8" -->
    <ScalarVariable
      name="stroke"
      valueReference="7"
      description="Stroke L_max of the paper&apos;s cases: the sinusoids&apos; peak-to-peak amplitude (m; Table 1: 0.058)"
      causality="parameter"
      variability="fixed"
      initial="exact">
      <Real unit="m" min="1e-3" max="1" start="0.058"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1"/>
      <Unknown index="2"/>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
