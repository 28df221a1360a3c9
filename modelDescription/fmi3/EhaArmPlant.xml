<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="EhaArmPlant"
  instantiationToken="{50f41451-54a6-727d-2de1-a041235076da}"
  description="2-DOF arm driven by two electro-hydraulic servo actuators (Guo et al., ISA Transactions 2017, eq. 1-2, Tables 1-2), coupled or paper load model"
  author="eha contributors"
  version="0.1.0"
  copyright="eha contributors"
  license="MIT OR Apache-2.0"
  generationTool="eha 0.1.0 (Rust FMI 2.0/3.0 layer)"
  variableNamingConvention="structured">
  <CoSimulation
    modelIdentifier="EhaArmPlant"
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
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/></Unit>
    <Unit name="V"><BaseUnit kg="1" m="2" s="-3" A="-1"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/V"><BaseUnit kg="-1" m="-1" s="3" A="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="m2"><BaseUnit m="2"/></Unit>
    <Unit name="m3"><BaseUnit m="3"/></Unit>
    <Unit name="m3/(s.Pa)"><BaseUnit kg="-1" m="4" s="1"/></Unit>
    <Unit name="m3/s"><BaseUnit m="3" s="-1"/></Unit>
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
    <EnumerationType name="LoadModel" description="which load acts on the cylinders">
      <Item name="coupled" value="1" description="physically exact: the arm&apos;s inertia, Coriolis and gravity react on both rods through the mount geometry"/>
      <Item name="paper" value="2" description="the paper&apos;s model: the arm&apos;s Lagrange loads on the demanded motion act on the lumped masses of eq. (2)"/>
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
      name="u1"
      valueReference="0"
      description="Valve voltage of actuator 1 (shoulder), held over the step (V; clipped at +-voltage_limit)"
      causality="input"
      variability="continuous"
      declaredType="Voltage"
      unit="V"
      start="0"/>
    <Float64
      name="u2"
      valueReference="1"
      description="Valve voltage of actuator 2 (elbow), held over the step (V; clipped at +-voltage_limit)"
      causality="input"
      variability="continuous"
      declaredType="Voltage"
      unit="V"
      start="0"/>
    <Float64
      name="y1_ref"
      valueReference="2"
      description="Demanded position of cylinder 1 from mid-stroke (m); used only by load_model = paper"
      causality="input"
      variability="continuous"
      declaredType="Position"
      unit="m"
      start="0"/>
    <Float64
      name="y2_ref"
      valueReference="3"
      description="Demanded position of cylinder 2 from mid-stroke (m); used only by load_model = paper"
      causality="input"
      variability="continuous"
      declaredType="Position"
      unit="m"
      start="0"/>
    <Float64
      name="y1_ref_der"
      valueReference="4"
      description="Demanded velocity of cylinder 1 (m/s); used only by load_model = paper"
      causality="input"
      variability="continuous"
      declaredType="Velocity"
      unit="m/s"
      start="0"/>
    <Float64
      name="y2_ref_der"
      valueReference="5"
      description="Demanded velocity of cylinder 2 (m/s); used only by load_model = paper"
      causality="input"
      variability="continuous"
      declaredType="Velocity"
      unit="m/s"
      start="0"/>
    <Float64
      name="y1_ref_der2"
      valueReference="6"
      description="Demanded acceleration of cylinder 1 (m/s2); used only by load_model = paper"
      causality="input"
      variability="continuous"
      declaredType="Acceleration"
      unit="m/s2"
      start="0"/>
    <Float64
      name="y2_ref_der2"
      valueReference="7"
      description="Demanded acceleration of cylinder 2 (m/s2); used only by load_model = paper"
      causality="input"
      variability="continuous"
      declaredType="Acceleration"
      unit="m/s2"
      start="0"/>
    <Float64
      name="y1"
      valueReference="8"
      description="Position of cylinder 1 from mid-stroke, state x_11 of eq. (1) (m)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Position"
      unit="m"/>
    <Float64
      name="v1"
      valueReference="9"
      description="Velocity of cylinder 1, state x_12 (m/s)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Velocity"
      unit="m/s"/>
    <Float64
      name="pL1"
      valueReference="10"
      description="Load pressure of actuator 1, state x_13 (Pa)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Pressure"
      unit="Pa"/>
    <Float64
      name="xv1"
      valueReference="11"
      description="Servo-valve spool position of actuator 1, state x_14 (m)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Position"
      unit="m"/>
    <Float64
      name="y2"
      valueReference="12"
      description="Position of cylinder 2 from mid-stroke, state x_21 (m)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Position"
      unit="m"/>
    <Float64
      name="v2"
      valueReference="13"
      description="Velocity of cylinder 2, state x_22 (m/s)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Velocity"
      unit="m/s"/>
    <Float64
      name="pL2"
      valueReference="14"
      description="Load pressure of actuator 2, state x_23 (Pa)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Pressure"
      unit="Pa"/>
    <Float64
      name="xv2"
      valueReference="15"
      description="Servo-valve spool position of actuator 2, state x_24 (m)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Position"
      unit="m"/>
    <Float64
      name="a1"
      valueReference="16"
      description="Acceleration of cylinder 1 under the held voltage (m/s2)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Acceleration"
      unit="m/s2"/>
    <Float64
      name="a2"
      valueReference="17"
      description="Acceleration of cylinder 2 under the held voltage (m/s2)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Acceleration"
      unit="m/s2"/>
    <Float64
      name="theta1"
      valueReference="18"
      description="Shoulder joint angle, upper arm from the horizontal (rad)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Angle"
      unit="rad"/>
    <Float64
      name="theta2"
      valueReference="19"
      description="Elbow joint angle, forearm relative to the upper arm (rad)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Angle"
      unit="rad"/>
    <Float64
      name="FL1"
      valueReference="20"
      description="Load force on rod 1, F_L1 = F_net1 - m1*a1 against eq. (2)&apos;s lumped mass (N)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Force"
      unit="N"/>
    <Float64
      name="FL2"
      valueReference="21"
      description="Load force on rod 2, F_L2 = F_net2 - m2*a2 (N)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Force"
      unit="N"/>
    <Float64
      name="d1"
      valueReference="22"
      description="Disturbance d1 = FL1/m1 that the observers estimate (m/s2)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Acceleration"
      unit="m/s2"/>
    <Float64
      name="d2"
      valueReference="23"
      description="Disturbance d2 = FL2/m2 (m/s2)"
      causality="output"
      variability="continuous"
      initial="calculated"
      declaredType="Acceleration"
      unit="m/s2"/>
    <Enumeration
      name="load_model"
      valueReference="24"
      description="Load model: 1 coupled (physically exact, default), 2 paper (the paper&apos;s Lagrange loads on the demanded motion)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      declaredType="LoadModel"
      start="1"/>
    <Float64
      name="supply_pressure1"
      valueReference="100"
      description="Supply pressure p_s, eq. (2); Table 1: 40 bar (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="Pa"
      min="1e5"
      max="5e7"
      start="4e6"/>
    <Float64
      name="piston_area1"
      valueReference="101"
      description="Piston area A_p, eq. (2); Table 1: 4.91 cm2 (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m2"
      min="1e-6"
      max="0.1"
      start="4.91e-4"/>
    <Float64
      name="half_volume1"
      valueReference="102"
      description="Half volume of the cylinder V_t in 4*beta_e/V_t, eq. (2); Table 1: 8.74e-5 m3 (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m3"
      min="1e-8"
      max="0.1"
      start="8.74e-5"/>
    <Float64
      name="bulk_modulus1"
      valueReference="103"
      description="Effective bulk modulus beta_e, eq. (2); Table 1: 7e8 Pa (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="Pa"
      min="1e6"
      max="1e10"
      start="7e8"/>
    <Float64
      name="leakage_coefficient1"
      valueReference="104"
      description="Total leakage coefficient C_tl, eq. (2); Table 1: 2.5e-11 m3/(s.Pa) (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m3/(s.Pa)"
      min="0"
      max="1e-9"
      start="2.5e-11"/>
    <Float64
      name="viscous_damping1"
      valueReference="105"
      description="Viscous damping b, eq. (2); Table 1: 2200 N.s/m (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="N.s/m"
      min="0"
      max="1e6"
      start="2200"/>
    <Float64
      name="load_stiffness1"
      valueReference="106"
      description="Load spring constant K, eq. (2); Table 1: 0 (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="N/m"
      min="0"
      max="1e9"
      start="0"/>
    <Float64
      name="valve_gain1"
      valueReference="107"
      description="Servo-valve gain K_sv (spool travel per volt, counted once), eq. (2); Table 1: 5e-4 m/V (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m/V"
      min="1e-7"
      max="0.1"
      start="5e-4"/>
    <Float64
      name="valve_time_constant1"
      valueReference="108"
      description="Servo-valve time constant T_sv, eq. (2); Table 1: 10 ms (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="s"
      min="1e-5"
      max="1"
      start="0.01"/>
    <Float64
      name="rated_flow1"
      valueReference="109"
      description="Rated valve flow Q_N at K_sv*rated_voltage and rated_pressure_drop, which sets k_q of eq. (2); default C_d*w/rho*K_sv*10 V*sqrt(40 bar) (the paper&apos;s printed g_i2) (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m3/s"
      min="1e-7"
      max="0.1"
      start="1.7505882352941178e-4"/>
    <Float64
      name="rated_pressure_drop1"
      valueReference="110"
      description="Pressure drop at which rated_flow is rated; default 40 bar (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="Pa"
      min="1e4"
      max="5e7"
      start="4e6"/>
    <Float64
      name="rated_voltage1"
      valueReference="111"
      description="Valve voltage at which rated_flow is rated; default u_max = 10 V (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="V"
      min="0.1"
      max="100"
      start="10"/>
    <Float64
      name="supply_pressure2"
      valueReference="112"
      description="Supply pressure p_s, eq. (2); Table 1: 40 bar (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="Pa"
      min="1e5"
      max="5e7"
      start="4e6"/>
    <Float64
      name="piston_area2"
      valueReference="113"
      description="Piston area A_p, eq. (2); Table 1: 4.91 cm2 (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m2"
      min="1e-6"
      max="0.1"
      start="4.91e-4"/>
    <Float64
      name="half_volume2"
      valueReference="114"
      description="Half volume of the cylinder V_t in 4*beta_e/V_t, eq. (2); Table 1: 8.74e-5 m3 (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m3"
      min="1e-8"
      max="0.1"
      start="8.74e-5"/>
    <Float64
      name="bulk_modulus2"
      valueReference="115"
      description="Effective bulk modulus beta_e, eq. (2); Table 1: 7e8 Pa (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="Pa"
      min="1e6"
      max="1e10"
      start="7e8"/>
    <Float64
      name="leakage_coefficient2"
      valueReference="116"
      description="Total leakage coefficient C_tl, eq. (2); Table 1: 2.5e-11 m3/(s.Pa) (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m3/(s.Pa)"
      min="0"
      max="1e-9"
      start="2.5e-11"/>
    <Float64
      name="viscous_damping2"
      valueReference="117"
      description="Viscous damping b, eq. (2); Table 1: 2200 N.s/m (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="N.s/m"
      min="0"
      max="1e6"
      start="2200"/>
    <Float64
      name="load_stiffness2"
      valueReference="118"
      description="Load spring constant K, eq. (2); Table 1: 0 (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="N/m"
      min="0"
      max="1e9"
      start="0"/>
    <Float64
      name="valve_gain2"
      valueReference="119"
      description="Servo-valve gain K_sv (spool travel per volt, counted once), eq. (2); Table 1: 5e-4 m/V (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m/V"
      min="1e-7"
      max="0.1"
      start="5e-4"/>
    <Float64
      name="valve_time_constant2"
      valueReference="120"
      description="Servo-valve time constant T_sv, eq. (2); Table 1: 10 ms (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="s"
      min="1e-5"
      max="1"
      start="0.01"/>
    <Float64
      name="rated_flow2"
      valueReference="121"
      description="Rated valve flow Q_N at K_sv*rated_voltage and rated_pressure_drop, which sets k_q of eq. (2); default C_d*w/rho*K_sv*10 V*sqrt(40 bar) (the paper&apos;s printed g_i2) (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m3/s"
      min="1e-7"
      max="0.1"
      start="1.7505882352941178e-4"/>
    <Float64
      name="rated_pressure_drop2"
      valueReference="122"
      description="Pressure drop at which rated_flow is rated; default 40 bar (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="Pa"
      min="1e4"
      max="5e7"
      start="4e6"/>
    <Float64
      name="rated_voltage2"
      valueReference="123"
      description="Valve voltage at which rated_flow is rated; default u_max = 10 V (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="V"
      min="0.1"
      max="100"
      start="10"/>
    <Float64
      name="upper_arm_mass"
      valueReference="124"
      description="Upper-arm mass m1 (Table 2: 3.347 kg); also the paper&apos;s lumped mass of actuator 1 in eq. (2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="kg"
      min="1e-3"
      max="1e3"
      start="3.347"/>
    <Float64
      name="forearm_mass"
      valueReference="125"
      description="Forearm mass m2 (Table 2: 1.498 kg); also the paper&apos;s lumped mass of actuator 2 in eq. (2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="kg"
      min="1e-3"
      max="1e3"
      start="1.498"/>
    <Float64
      name="disc_mass"
      valueReference="126"
      description="Disc load mass m_f at the forearm (Table 2: 1.068 kg)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="kg"
      min="0"
      max="1e3"
      start="1.068"/>
    <Float64
      name="upper_arm_inertia"
      valueReference="127"
      description="Upper-arm inertia about the shoulder I1 (Table 2: 0.134 kg.m2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="kg.m2"
      min="1e-6"
      max="1e3"
      start="0.134"/>
    <Float64
      name="forearm_inertia"
      valueReference="128"
      description="Forearm inertia about the elbow without the disc I2 (Table 2: 0.030 kg.m2); with I2f it places the disc"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="kg.m2"
      min="1e-6"
      max="1e3"
      start="0.03"/>
    <Float64
      name="forearm_with_load_inertia"
      valueReference="129"
      description="Forearm inertia about the elbow including the disc I2f (Table 2: 0.045 kg.m2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="kg.m2"
      min="1e-6"
      max="1e3"
      start="0.045"/>
    <Float64
      name="upper_arm_length"
      valueReference="130"
      description="Upper-arm length P1P2, shoulder to elbow (Table 2: 0.35 m)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m"
      min="1e-3"
      max="10"
      start="0.35"/>
    <Float64
      name="upper_arm_centroid"
      valueReference="131"
      description="Shoulder to upper-arm centroid P1Pm1 (Table 2: 0.16 m)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m"
      min="0"
      max="10"
      start="0.16"/>
    <Float64
      name="forearm_centroid"
      valueReference="132"
      description="Elbow to forearm centroid P2Pm2 (Table 2: 0.12 m)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m"
      min="0"
      max="10"
      start="0.12"/>
    <Float64
      name="upper_arm_centroid_angle"
      valueReference="133"
      description="Eccentric angle of the upper-arm centroid epsilon_m1 (Table 2: 7.9 deg)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="rad"
      min="-3.141592653589793"
      max="3.141592653589793"
      start="0.13788101090755203"/>
    <Float64
      name="gravity"
      valueReference="134"
      description="Gravitational acceleration g"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m/s2"
      min="0"
      max="100"
      start="9.81"/>
    <Float64
      name="rod_pin_radius1"
      valueReference="135"
      description="Joint to rod pin distance a of the triangle mount (default 40 mm) (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m"
      min="1e-3"
      max="1"
      start="0.04"/>
    <Float64
      name="barrel_pin_radius1"
      valueReference="136"
      description="Joint to barrel pin distance c of the triangle mount (default 250 mm) (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m"
      min="1e-3"
      max="10"
      start="0.25"/>
    <Float64
      name="cylinder_mid_length1"
      valueReference="137"
      description="Pin-to-pin cylinder length L_mid at mid-stroke y = 0 (default 250 mm) (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m"
      min="1e-3"
      max="10"
      start="0.25"/>
    <Float64
      name="joint_angle_mid1"
      valueReference="138"
      description="Joint angle at mid-stroke (shoulder: absolute, 0 = horizontal; elbow: relative, -pi/2 = forearm hanging) (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="rad"
      min="-6.283185307179586"
      max="6.283185307179586"
      start="0"/>
    <Float64
      name="end_stop1"
      valueReference="139"
      description="End stops at +-end_stop from mid-stroke (default 32 mm, outside the +-29 mm demand range) (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m"
      min="1e-3"
      max="1"
      start="0.032"/>
    <Float64
      name="end_stop_stiffness1"
      valueReference="140"
      description="End-stop contact stiffness (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="N/m"
      min="1e3"
      max="1e10"
      start="1e8"/>
    <Float64
      name="end_stop_damping1"
      valueReference="141"
      description="End-stop contact damping (ramped in over the first 0.1 mm) (actuator 1)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="N.s/m"
      min="0"
      max="1e7"
      start="5e4"/>
    <Float64
      name="rod_mass1"
      valueReference="142"
      description="Rod and piston mass of cylinder 1, moved with the arm (coupled load model); default 0.4 kg"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="kg"
      min="1e-3"
      max="100"
      start="0.4"/>
    <Float64
      name="rod_pin_radius2"
      valueReference="143"
      description="Joint to rod pin distance a of the triangle mount (default 40 mm) (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m"
      min="1e-3"
      max="1"
      start="0.04"/>
    <Float64
      name="barrel_pin_radius2"
      valueReference="144"
      description="Joint to barrel pin distance c of the triangle mount (default 250 mm) (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m"
      min="1e-3"
      max="10"
      start="0.25"/>
    <Float64
      name="cylinder_mid_length2"
      valueReference="145"
      description="Pin-to-pin cylinder length L_mid at mid-stroke y = 0 (default 250 mm) (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m"
      min="1e-3"
      max="10"
      start="0.25"/>
    <Float64
      name="joint_angle_mid2"
      valueReference="146"
      description="Joint angle at mid-stroke (shoulder: absolute, 0 = horizontal; elbow: relative, -pi/2 = forearm hanging) (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="rad"
      min="-6.283185307179586"
      max="6.283185307179586"
      start="-1.5707963267948966"/>
    <Float64
      name="end_stop2"
      valueReference="147"
      description="End stops at +-end_stop from mid-stroke (default 32 mm, outside the +-29 mm demand range) (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m"
      min="1e-3"
      max="1"
      start="0.032"/>
    <Float64
      name="end_stop_stiffness2"
      valueReference="148"
      description="End-stop contact stiffness (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="N/m"
      min="1e3"
      max="1e10"
      start="1e8"/>
    <Float64
      name="end_stop_damping2"
      valueReference="149"
      description="End-stop contact damping (ramped in over the first 0.1 mm) (actuator 2)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="N.s/m"
      min="0"
      max="1e7"
      start="5e4"/>
    <Float64
      name="rod_mass2"
      valueReference="150"
      description="Rod and piston mass of cylinder 2, moved with the arm (coupled load model); default 0.4 kg"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="kg"
      min="1e-3"
      max="100"
      start="0.4"/>
    <Float64
      name="y1_start"
      valueReference="151"
      description="Initial position of cylinder 1 from mid-stroke (starts at rest, pressure holding gravity)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m"
      min="-1"
      max="1"
      start="0"/>
    <Float64
      name="y2_start"
      valueReference="152"
      description="Initial position of cylinder 2 from mid-stroke (starts at rest, pressure holding gravity)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="m"
      min="-1"
      max="1"
      start="0"/>
    <Float64
      name="internal_step"
      valueReference="153"
      description="Largest RK4 substep inside one plant step (the step is split into equal substeps)"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="s"
      min="1e-7"
      max="1e-3"
      start="5e-5"/>
    <Float64
      name="valve_transition_pressure"
      valueReference="154"
      description="Pressure drop below which the orifice root is replaced by its C1 linearised core"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="Pa"
      min="1"
      max="1e7"
      start="1e5"/>
    <Float64
      name="voltage_limit"
      valueReference="155"
      description="Servo amplifier input limit: the valve voltages are clipped at +-voltage_limit"
      causality="parameter"
      variability="fixed"
      initial="exact"
      unit="V"
      min="0.1"
      max="1e3"
      start="10"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="9" dependencies=""/>
    <Output valueReference="10" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="12" dependencies=""/>
    <Output valueReference="13" dependencies=""/>
    <Output valueReference="14" dependencies=""/>
    <Output valueReference="15" dependencies=""/>
    <Output valueReference="16" dependencies=""/>
    <Output valueReference="17" dependencies=""/>
    <Output valueReference="18" dependencies=""/>
    <Output valueReference="19" dependencies=""/>
    <Output valueReference="20" dependencies=""/>
    <Output valueReference="21" dependencies=""/>
    <Output valueReference="22" dependencies=""/>
    <Output valueReference="23" dependencies=""/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="9"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="14"/>
    <InitialUnknown valueReference="15"/>
    <InitialUnknown valueReference="16"/>
    <InitialUnknown valueReference="17"/>
    <InitialUnknown valueReference="18"/>
    <InitialUnknown valueReference="19"/>
    <InitialUnknown valueReference="20"/>
    <InitialUnknown valueReference="21"/>
    <InitialUnknown valueReference="22"/>
    <InitialUnknown valueReference="23"/>
  </ModelStructure>
</fmiModelDescription>
