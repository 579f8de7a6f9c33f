<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="FlexCompensation"
  guid="{83119470-2888-567c-a5ad-351b93c8dbb8}"
  description="Redundancy resolution that cancels the torsion of the elastic joints of a planar arm with rigid and elastic joints (Lin 1993, ch. 6)"
  author="The flexarm developers"
  version="0.1.0"
  copyright="Copyright (c) 2026 the flexarm developers"
  license="MIT OR Apache-2.0"
  generationTool="flexarm 0.1.0"
  generationDateAndTime="2026-12-15T00:00:00Z"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="FlexCompensation"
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
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
      <DisplayUnit name="deg/s2" factor="57.29577951308232"/>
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
    <Unit name="m/s3">
      <BaseUnit m="1" s="-3"/>
    </Unit>
    <Unit name="m/s4">
      <BaseUnit m="1" s="-4"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="1/s2">
      <BaseUnit s="-2"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Errors: invalid parameters, non-finite inputs, failed calls"/>
    <Category name="logStatusWarning" description="Warnings: the call succeeded with a caveat (it returns fmi2Warning)"/>
    <Category name="logStatusDiscard" description="Steps that could not be taken (fmi2DoStep returns fmi2Discard)"/>
    <Category name="logAll" description="Every call into the FMU"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="6.0" tolerance="1e-8" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="beta_p" valueReference="0" description="Cartesian position gain β_p (6.4.1, 6.4.2)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s2" min="0.0" start="700.0"/>
    </ScalarVariable>
    <ScalarVariable name="beta_v" valueReference="1" description="Cartesian velocity gain β_v (6.4.1, 6.4.2)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s" min="0.0" start="135.0"/>
    </ScalarVariable>
    <ScalarVariable name="K_pm" valueReference="2" description="Motor position gain K_pm (6.4.5, 6.4.18)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s2" min="0.0" start="730.0"/>
    </ScalarVariable>
    <ScalarVariable name="K_vm" valueReference="3" description="Motor velocity gain K_vm (6.4.5, 6.4.18)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s" min="0.0" start="90.0"/>
    </ScalarVariable>
    <ScalarVariable name="approach" valueReference="4" description="Compensation approach (1 = indirect, 2 = direct)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="motor_law" valueReference="5" description="Motor law (1 = compensate, 2 = cancel_spring)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="compensation" valueReference="6" description="true: the self-motion cancels the torsion; false: ξ = 0 (minimum joint acceleration), the baselines" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="alpha0" valueReference="7" description="Largest damping α₀ of the solve for ξ_p (2.3.14); 0 = plain pseudo-inverse" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" min="0.0" start="0.25"/>
    </ScalarVariable>
    <ScalarVariable name="h0" valueReference="8" description="The damping acts below this measure h₀ of A (h = sqrt(det(A Aᵀ)), or its smallest singular value for r &lt; s)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" min="0.0" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="jacobian.alpha0" valueReference="9" description="Largest damping of J⁺ near a kinematic singularity, relative to the reach R (the sum of the link lengths): α₀ = jacobian.alpha0·R² [m²] is added to J Jᵀ (default 0.01/9: 0.01 m² on the 3 m thesis arm)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" min="0.0" start="0.0011111111111111111"/>
    </ScalarVariable>
    <ScalarVariable name="jacobian.w0" valueReference="10" description="Kinematic singular region, relative to the reach R (the sum of the link lengths): below the manipulability w₀ = (jacobian.w0·R)^m, w = sqrt(det(J Jᵀ)), m the task dimension, J⁺ is damped (jacobian.alpha0) and so is the self-motion (jacobian.self_motion) (default √0.35/3 = 0.1972: 0.35 m² on the 3 m thesis arm). At the defaults the S6 arm driven into its stretched pose keeps |tau| below 1e4 N.m" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" min="0.0" start="0.19720265943665385"/>
    </ScalarVariable>
    <ScalarVariable name="jacobian.self_motion" valueReference="11" description="Self-motion damping k_s in the kinematic singular region: the resolved acceleration gets −k_s(1 − w²/w₀²)²(I − J*J) q̇ (0: none)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s" min="0.0" start="20.0"/>
    </ScalarVariable>
    <ScalarVariable name="secondary" valueReference="12" description="Secondary criterion for r &gt; s (1 = minimum_norm, 2 = self_motion)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="lambda" valueReference="13" description="Gain λ of the joint-range term of the secondary criterion" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="secondary.damping" valueReference="14" description="Damping κ of the remaining self-motion in the secondary criterion" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s" min="0.0" start="5.0"/>
    </ScalarVariable>
    <ScalarVariable name="input_delay_steps" valueReference="15" description="Age of the inputs when outputs are read after doStep; old inputs are predicted to the current time (-1 = auto, 0 = current, 1 = one_step)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="-1" max="1" start="-1"/>
    </ScalarVariable>
    <ScalarVariable name="torque_hold" valueReference="16" description="Torque handed out for the master&apos;s zero-order hold over a step: the law&apos;s at the step&apos;s start, or extrapolated to the step&apos;s middle (0 = step_start, 1 = mid_step)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[1].length" valueReference="17" description="Controller model: length of link 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[1].mass" valueReference="18" description="Controller model: mass of link 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0.0" start="10.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[1].com" valueReference="19" description="Controller model: distance of the centre of mass from its joint, link 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[1].inertia" valueReference="20" description="Controller model: rotational inertia about the centre of mass, link 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[2].length" valueReference="21" description="Controller model: length of link 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[2].mass" valueReference="22" description="Controller model: mass of link 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0.0" start="10.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[2].com" valueReference="23" description="Controller model: distance of the centre of mass from its joint, link 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[2].inertia" valueReference="24" description="Controller model: rotational inertia about the centre of mass, link 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[3].length" valueReference="25" description="Controller model: length of link 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[3].mass" valueReference="26" description="Controller model: mass of link 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0.0" start="10.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[3].com" valueReference="27" description="Controller model: distance of the centre of mass from its joint, link 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[3].inertia" valueReference="28" description="Controller model: rotational inertia about the centre of mass, link 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[1].elastic" valueReference="29" description="Controller model: joint 1 is elastic (false: rigid)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[1].stiffness" valueReference="30" description="Controller model: spring stiffness K of joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" min="0.0" start="100.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.motor[1].inertia" valueReference="31" description="Controller model: rotor inertia D_m of motor 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[2].elastic" valueReference="32" description="Controller model: joint 2 is elastic (false: rigid)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[2].stiffness" valueReference="33" description="Controller model: spring stiffness K of joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" min="0.0" start="100.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.motor[2].inertia" valueReference="34" description="Controller model: rotor inertia D_m of motor 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[3].elastic" valueReference="35" description="Controller model: joint 3 is elastic (false: rigid)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[3].stiffness" valueReference="36" description="Controller model: spring stiffness K of joint 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" min="0.0" start="100.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.motor[3].inertia" valueReference="37" description="Controller model: rotor inertia D_m of motor 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.gravity[1]" valueReference="38" description="Controller model: gravity, x component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.gravity[2]" valueReference="39" description="Controller model: gravity, y component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q[1]" valueReference="40" description="Measured link angle of joint 1" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="1.0471975511965976"/>
    </ScalarVariable>
    <ScalarVariable name="q[2]" valueReference="41" description="Measured link angle of joint 2" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="-2.0943951023931953"/>
    </ScalarVariable>
    <ScalarVariable name="q[3]" valueReference="42" description="Measured link angle of joint 3" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="1.0471975511965976"/>
    </ScalarVariable>
    <ScalarVariable name="dq[1]" valueReference="43" description="Measured link rate of joint 1" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dq[2]" valueReference="44" description="Measured link rate of joint 2" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dq[3]" valueReference="45" description="Measured link rate of joint 3" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="qm[1]" valueReference="46" description="Measured motor angle of joint 1" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="1.0471975511965976"/>
    </ScalarVariable>
    <ScalarVariable name="qm[2]" valueReference="47" description="Measured motor angle of joint 2" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="-2.0943951023931953"/>
    </ScalarVariable>
    <ScalarVariable name="qm[3]" valueReference="48" description="Measured motor angle of joint 3" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="1.0471975511965976"/>
    </ScalarVariable>
    <ScalarVariable name="dqm[1]" valueReference="49" description="Measured motor rate of joint 1" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dqm[2]" valueReference="50" description="Measured motor rate of joint 2" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dqm[3]" valueReference="51" description="Measured motor rate of joint 3" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="xd[1]" valueReference="52" description="Desired tip path, time derivative 0, x component" causality="input" variability="continuous">
      <Real unit="m" start="2.0"/>
    </ScalarVariable>
    <ScalarVariable name="xd[2]" valueReference="53" description="Desired tip path, time derivative 0, y component" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dxd[1]" valueReference="54" description="Desired tip path, time derivative 1, x component" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dxd[2]" valueReference="55" description="Desired tip path, time derivative 1, y component" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d2xd[1]" valueReference="56" description="Desired tip path, time derivative 2, x component" causality="input" variability="continuous">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d2xd[2]" valueReference="57" description="Desired tip path, time derivative 2, y component" causality="input" variability="continuous">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d3xd[1]" valueReference="58" description="Desired tip path, time derivative 3, x component" causality="input" variability="continuous">
      <Real unit="m/s3" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d3xd[2]" valueReference="59" description="Desired tip path, time derivative 3, y component" causality="input" variability="continuous">
      <Real unit="m/s3" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d4xd[1]" valueReference="60" description="Desired tip path, time derivative 4, x component" causality="input" variability="continuous">
      <Real unit="m/s4" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d4xd[2]" valueReference="61" description="Desired tip path, time derivative 4, y component" causality="input" variability="continuous">
      <Real unit="m/s4" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="tau[1]" valueReference="62" description="Torque: on the link for a rigid joint (6.4.1), of the motor for an elastic one (6.4.4/6.4.5); joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau[2]" valueReference="63" description="Torque: on the link for a rigid joint (6.4.1), of the motor for an elastic one (6.4.4/6.4.5); joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau[3]" valueReference="64" description="Torque: on the link for a rigid joint (6.4.1), of the motor for an elastic one (6.4.4/6.4.5); joint 3" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="e_x[1]" valueReference="65" description="Tip error x_d − Λ(q_l), x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="e_x[2]" valueReference="66" description="Tip error x_d − Λ(q_l), y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="q_md[1]" valueReference="67" description="Desired motor angle (6.4.2; 0 for a rigid joint) of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="q_md[2]" valueReference="68" description="Desired motor angle (6.4.2; 0 for a rigid joint) of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="q_md[3]" valueReference="69" description="Desired motor angle (6.4.2; 0 for a rigid joint) of joint 3" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="gamma[1]" valueReference="70" description="State γ of 6.4.18 (0 for a rigid joint) of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="gamma[2]" valueReference="71" description="State γ of 6.4.18 (0 for a rigid joint) of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="gamma[3]" valueReference="72" description="State γ of 6.4.18 (0 for a rigid joint) of joint 3" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="xi_p[1]" valueReference="73" description="Self-motion coordinate ξ_p (ξ = P ξ_p), component 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="A[1,1]" valueReference="74" description="Coupling A = [D21 D22] P, row of joint 1 (0 if rigid), column 1: how self-motion k moves that joint&apos;s torque" causality="output" variability="continuous" initial="calculated">
      <Real unit="kg.m2"/>
    </ScalarVariable>
    <ScalarVariable name="A[2,1]" valueReference="75" description="Coupling A = [D21 D22] P, row of joint 2 (0 if rigid), column 1: how self-motion k moves that joint&apos;s torque" causality="output" variability="continuous" initial="calculated">
      <Real unit="kg.m2"/>
    </ScalarVariable>
    <ScalarVariable name="A[3,1]" valueReference="76" description="Coupling A = [D21 D22] P, row of joint 3 (0 if rigid), column 1: how self-motion k moves that joint&apos;s torque" causality="output" variability="continuous" initial="calculated">
      <Real unit="kg.m2"/>
    </ScalarVariable>
    <ScalarVariable name="damping" valueReference="77" description="Damping α of the solve for ξ_p (2.3.14)" causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="measure" valueReference="78" description="Measure h of A = [D21 D22] P: sqrt(det(A Aᵀ)), or the smallest singular value for r &lt; s" causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="torsion[1]" valueReference="79" description="Torsion q_m − q_l (0 for a rigid joint) of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="torsion[2]" valueReference="80" description="Torsion q_m − q_l (0 for a rigid joint) of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="torsion[3]" valueReference="81" description="Torsion q_m − q_l (0 for a rigid joint) of joint 3" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="solver.rtol" valueReference="82" description="Relative tolerance of the DOPRI5 that advances the controller states inside doStep, with the model&apos;s prediction of the plant under the held torque" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0.0" start="1e-8"/>
    </ScalarVariable>
    <ScalarVariable name="solver.atol" valueReference="83" description="Absolute tolerance of that integration (on angles in rad and rates in rad/s alike)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0.0" start="1e-10"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="63" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="64" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="65" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="66" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="67" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="68" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="69" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="70" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="71" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="72" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="73" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="74" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="75" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="76" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="77" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="78" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="79" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="80" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="81" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
      <Unknown index="82" dependencies="41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="63"/>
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
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
