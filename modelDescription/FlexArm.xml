<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="FlexArm"
  guid="{111268c2-bd0e-591f-af5b-7ffcebfe79a5}"
  description="Planar 3-link arm with elastic (Spong model) or rigid joints, viscous and Coulomb friction and gravity, driven by motor torques (zero-order hold), integrated by an adaptive Dormand-Prince 5(4) solver inside doStep (Z. Lin, Dynamic Control of Kinematically Redundant Manipulators, 1993, ch. 3)"
  author="The flexarm developers"
  version="0.1.0"
  copyright="Copyright (c) 2026 the flexarm developers"
  license="MIT OR Apache-2.0"
  generationTool="flexarm 0.1.0"
  generationDateAndTime="2026-12-15T00:00:00Z"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="FlexArm"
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
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
      <DisplayUnit name="mm" factor="1000.0"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="s/m">
      <BaseUnit m="-1" s="1"/>
    </Unit>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Errors: invalid parameters, non-finite inputs, failed calls"/>
    <Category name="logStatusWarning" description="Warnings: the call succeeded with a caveat (it returns fmi2Warning)"/>
    <Category name="logStatusDiscard" description="Steps that could not be taken (fmi2DoStep returns fmi2Discard)"/>
    <Category name="logEvents" description="Events located inside a step: contact onset and separation"/>
    <Category name="logAll" description="Every call into the FMU"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="10.0" tolerance="1e-10" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="link[1].length" valueReference="0" description="Length of link 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="link[1].mass" valueReference="1" description="Mass of link 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0.0" start="10.0"/>
    </ScalarVariable>
    <ScalarVariable name="link[1].com" valueReference="2" description="Distance of the centre of mass of link 1 from joint 1, along the link" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="link[1].inertia" valueReference="3" description="Rotational inertia of link 1 about its centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="link[2].length" valueReference="4" description="Length of link 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="link[2].mass" valueReference="5" description="Mass of link 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0.0" start="10.0"/>
    </ScalarVariable>
    <ScalarVariable name="link[2].com" valueReference="6" description="Distance of the centre of mass of link 2 from joint 2, along the link" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="link[2].inertia" valueReference="7" description="Rotational inertia of link 2 about its centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="link[3].length" valueReference="8" description="Length of link 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="link[3].mass" valueReference="9" description="Mass of link 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0.0" start="10.0"/>
    </ScalarVariable>
    <ScalarVariable name="link[3].com" valueReference="10" description="Distance of the centre of mass of link 3 from joint 3, along the link" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="link[3].inertia" valueReference="11" description="Rotational inertia of link 3 about its centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="joint[1].elastic" valueReference="12" description="Joint 1 has a torsional spring between motor and link (false: rigid joint, the motor drives the link directly)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="joint[1].stiffness" valueReference="13" description="Stiffness K of the spring of joint 1 (elastic joints)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" min="0.0" start="100.0"/>
    </ScalarVariable>
    <ScalarVariable name="joint[1].damping" valueReference="14" description="Damping of the spring of joint 1, in parallel with it (elastic joints)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="motor[1].inertia" valueReference="15" description="Rotor inertia of motor 1: its own coordinate for an elastic joint, added to the link inertia for a rigid one" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="joint[1].viscous" valueReference="16" description="Viscous friction of joint 1, on the motor shaft (on the joint if rigid)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="joint[1].coulomb" valueReference="17" description="Coulomb friction torque of joint 1, on the motor shaft (on the joint if rigid): the breakaway torque" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="joint[2].elastic" valueReference="18" description="Joint 2 has a torsional spring between motor and link (false: rigid joint, the motor drives the link directly)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="joint[2].stiffness" valueReference="19" description="Stiffness K of the spring of joint 2 (elastic joints)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" min="0.0" start="100.0"/>
    </ScalarVariable>
    <ScalarVariable name="joint[2].damping" valueReference="20" description="Damping of the spring of joint 2, in parallel with it (elastic joints)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="motor[2].inertia" valueReference="21" description="Rotor inertia of motor 2: its own coordinate for an elastic joint, added to the link inertia for a rigid one" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="joint[2].viscous" valueReference="22" description="Viscous friction of joint 2, on the motor shaft (on the joint if rigid)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="joint[2].coulomb" valueReference="23" description="Coulomb friction torque of joint 2, on the motor shaft (on the joint if rigid): the breakaway torque" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="joint[3].elastic" valueReference="24" description="Joint 3 has a torsional spring between motor and link (false: rigid joint, the motor drives the link directly)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="joint[3].stiffness" valueReference="25" description="Stiffness K of the spring of joint 3 (elastic joints)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" min="0.0" start="100.0"/>
    </ScalarVariable>
    <ScalarVariable name="joint[3].damping" valueReference="26" description="Damping of the spring of joint 3, in parallel with it (elastic joints)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="motor[3].inertia" valueReference="27" description="Rotor inertia of motor 3: its own coordinate for an elastic joint, added to the link inertia for a rigid one" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="joint[3].viscous" valueReference="28" description="Viscous friction of joint 3, on the motor shaft (on the joint if rigid)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="joint[3].coulomb" valueReference="29" description="Coulomb friction torque of joint 3, on the motor shaft (on the joint if rigid): the breakaway torque" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="friction.coulomb_velocity" valueReference="30" description="Stick band of the Coulomb friction: below this rate a motor is held (up to coulomb) and a rigid joint&apos;s friction is coulomb·rate/coulomb_velocity" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" displayUnit="deg/s" min="0.0" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="gravity[1]" valueReference="31" description="Gravity acceleration, x component (0: horizontal arm as in the thesis)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="gravity[2]" valueReference="32" description="Gravity acceleration, y component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q_start[1]" valueReference="33" description="Initial angle of link 1 (relative to link 0, or to the x axis for link 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="1.0471975511965976"/>
    </ScalarVariable>
    <ScalarVariable name="q_start[2]" valueReference="34" description="Initial angle of link 2 (relative to link 1, or to the x axis for link 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="-2.0943951023931953"/>
    </ScalarVariable>
    <ScalarVariable name="q_start[3]" valueReference="35" description="Initial angle of link 3 (relative to link 2, or to the x axis for link 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="1.0471975511965976"/>
    </ScalarVariable>
    <ScalarVariable name="dq_start[1]" valueReference="36" description="Initial rate of joint 1 (link side)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dq_start[2]" valueReference="37" description="Initial rate of joint 2 (link side)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dq_start[3]" valueReference="38" description="Initial rate of joint 3 (link side)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="qm_start_relaxed" valueReference="39" description="true: every elastic joint starts with its spring relaxed (motor angle and rate equal to the link&apos;s; qm_start and dqm_start are ignored); false: the motors start at qm_start, dqm_start" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="qm_start_static" valueReference="40" description="true: every elastic joint&apos;s motor starts where its spring holds the link still under gravity, qm = q + G_i(q)/K_i, at the link&apos;s rate (overrides qm_start_relaxed and qm_start); the static start for an arm with gravity" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="qm_start[1]" valueReference="41" description="Initial motor angle of joint 1 (elastic joint, qm_start_relaxed = false)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="1.0471975511965976"/>
    </ScalarVariable>
    <ScalarVariable name="qm_start[2]" valueReference="42" description="Initial motor angle of joint 2 (elastic joint, qm_start_relaxed = false)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="-2.0943951023931953"/>
    </ScalarVariable>
    <ScalarVariable name="qm_start[3]" valueReference="43" description="Initial motor angle of joint 3 (elastic joint, qm_start_relaxed = false)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="1.0471975511965976"/>
    </ScalarVariable>
    <ScalarVariable name="dqm_start[1]" valueReference="44" description="Initial motor rate of joint 1 (elastic joint, qm_start_relaxed = false)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dqm_start[2]" valueReference="45" description="Initial motor rate of joint 2 (elastic joint, qm_start_relaxed = false)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dqm_start[3]" valueReference="46" description="Initial motor rate of joint 3 (elastic joint, qm_start_relaxed = false)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="solver.rtol" valueReference="47" description="Relative tolerance of the DOPRI5 integrator inside doStep" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0.0" start="1e-10"/>
    </ScalarVariable>
    <ScalarVariable name="solver.atol" valueReference="48" description="Absolute tolerance of the integrator (on angles in rad and rates in rad/s alike)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0.0" start="1e-12"/>
    </ScalarVariable>
    <ScalarVariable name="solver.max_steps" valueReference="49" description="Most integrator steps (accepted + rejected) in one doStep; more makes the step fail (fmi2Discard)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" start="100000"/>
    </ScalarVariable>
    <ScalarVariable name="solver.max_step" valueReference="50" description="Largest internal step: bounds how far the integrator looks between two checks of the contact, so that a touch and a release within one step are not missed" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.0" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="surface.enabled" valueReference="51" description="A workpiece surface (half-plane) that the tip can touch (thesis ch. 4)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="surface.point[1]" valueReference="52" description="A point on the surface, x component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="surface.point[2]" valueReference="53" description="A point on the surface, y component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="surface.normal[1]" valueReference="54" description="Unit normal of the surface, pointing out of the material into free space (default: the floor y &lt;= 0), x component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="surface.normal[2]" valueReference="55" description="Unit normal of the surface, pointing out of the material into free space (default: the floor y &lt;= 0), y component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="surface.stiffness" valueReference="56" description="Contact stiffness k of Hunt-Crossley&apos;s F_n = k d (1 + c d&apos;)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" min="0.0" start="100000.0"/>
    </ScalarVariable>
    <ScalarVariable name="surface.damping" valueReference="57" description="Hunt-Crossley damping c; F_n is clamped at &gt;= 0, so the surface never pulls" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s/m" min="0.0" start="0.2"/>
    </ScalarVariable>
    <ScalarVariable name="surface.friction" valueReference="58" description="Coulomb friction coefficient along the surface" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="surface.friction_velocity" valueReference="59" description="Tangential speed of the tanh smoothing of the surface friction" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" min="0.0" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="tau[1]" valueReference="60" description="Torque of motor 1 (on the link directly if joint 1 is rigid)" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="tau[2]" valueReference="61" description="Torque of motor 2 (on the link directly if joint 2 is rigid)" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="tau[3]" valueReference="62" description="Torque of motor 3 (on the link directly if joint 3 is rigid)" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q[1]" valueReference="63" description="Angle of link 1 (relative)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="q[2]" valueReference="64" description="Angle of link 2 (relative)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="q[3]" valueReference="65" description="Angle of link 3 (relative)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="dq[1]" valueReference="66" description="Rate of joint 1 (link side)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="dq[2]" valueReference="67" description="Rate of joint 2 (link side)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="dq[3]" valueReference="68" description="Rate of joint 3 (link side)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="qm[1]" valueReference="69" description="Motor angle of joint 1 (equals q[1] if rigid)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="qm[2]" valueReference="70" description="Motor angle of joint 2 (equals q[2] if rigid)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="qm[3]" valueReference="71" description="Motor angle of joint 3 (equals q[3] if rigid)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="dqm[1]" valueReference="72" description="Motor rate of joint 1 (equals dq[1] if rigid)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="dqm[2]" valueReference="73" description="Motor rate of joint 2 (equals dq[2] if rigid)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="dqm[3]" valueReference="74" description="Motor rate of joint 3 (equals dq[3] if rigid)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="tip[1]" valueReference="75" description="Tip position, x" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="tip[2]" valueReference="76" description="Tip position, y" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="tip_velocity[1]" valueReference="77" description="Tip velocity, x" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="tip_velocity[2]" valueReference="78" description="Tip velocity, y" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="spring_torque[1]" valueReference="79" description="Torque of the spring-damper of joint 1 on its link, K(qm - q) + d(dqm - dq); 0 if rigid" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="spring_torque[2]" valueReference="80" description="Torque of the spring-damper of joint 2 on its link, K(qm - q) + d(dqm - dq); 0 if rigid" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="spring_torque[3]" valueReference="81" description="Torque of the spring-damper of joint 3 on its link, K(qm - q) + d(dqm - dq); 0 if rigid" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="energy" valueReference="82" description="Mechanical energy: kinetic (links and rotors) + gravity potential + springs + surface compression" causality="output" variability="continuous" initial="calculated">
      <Real unit="J"/>
    </ScalarVariable>
    <ScalarVariable name="contact_force[1]" valueReference="83" description="Force of the surface on the tip, x" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="contact_force[2]" valueReference="84" description="Force of the surface on the tip, y" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="peak_contact_force" valueReference="85" description="Largest magnitude of the contact force during the last communication step, at the integrator&apos;s internal steps and located events (independent of the communication step, unlike samples of contact_force)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="penetration" valueReference="86" description="Depth d of the tip inside the surface (negative: distance above it; 0 without a surface)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="in_contact" valueReference="87" description="The tip is inside the surface (d &gt; 0)" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="64" dependencies=""/>
      <Unknown index="65" dependencies=""/>
      <Unknown index="66" dependencies=""/>
      <Unknown index="67" dependencies=""/>
      <Unknown index="68" dependencies=""/>
      <Unknown index="69" dependencies=""/>
      <Unknown index="70" dependencies=""/>
      <Unknown index="71" dependencies=""/>
      <Unknown index="72" dependencies=""/>
      <Unknown index="73" dependencies=""/>
      <Unknown index="74" dependencies=""/>
      <Unknown index="75" dependencies=""/>
      <Unknown index="76" dependencies=""/>
      <Unknown index="77" dependencies=""/>
      <Unknown index="78" dependencies=""/>
      <Unknown index="79" dependencies=""/>
      <Unknown index="80" dependencies=""/>
      <Unknown index="81" dependencies=""/>
      <Unknown index="82" dependencies=""/>
      <Unknown index="83" dependencies=""/>
      <Unknown index="84" dependencies=""/>
      <Unknown index="85" dependencies=""/>
      <Unknown index="86" dependencies=""/>
      <Unknown index="87" dependencies=""/>
      <Unknown index="88" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="64"/>
      <Unknown index="65"/>
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="69"/>
      <Unknown index="70"/>
      <Unknown index="71"/>
      <Unknown index="72"/>
      <Unknown index="73"/>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
