<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="HybridCartesianJoint"
  guid="{18bac8db-d3af-5d25-a334-d695c6719aaf}"
  description="Hybrid Cartesian-joint control of the redundant 3-joint planar arm with elastic joints (Lin 1993, ch. 5; rigid joints take the link torque directly)"
  author="The flexarm developers"
  version="0.1.0"
  copyright="Copyright (c) 2026 the flexarm developers"
  license="MIT OR Apache-2.0"
  generationTool="flexarm 0.1.0"
  generationDateAndTime="2026-12-15T00:00:00Z"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="HybridCartesianJoint"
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
    <Unit name="s">
      <BaseUnit s="1"/>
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
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Errors: invalid parameters, non-finite inputs, failed calls"/>
    <Category name="logStatusWarning" description="Warnings: the call succeeded with a caveat (it returns fmi2Warning)"/>
    <Category name="logStatusDiscard" description="Steps that could not be taken (fmi2DoStep returns fmi2Discard)"/>
    <Category name="logAll" description="Every call into the FMU"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="6.0" tolerance="1e-8" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="beta_p" valueReference="0" description="Cartesian position gain β_p (5.5.4, 5.5.5)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s2" min="0.0" start="200.0"/>
    </ScalarVariable>
    <ScalarVariable name="beta_v" valueReference="1" description="Cartesian velocity gain β_v (5.5.4, 5.5.5)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s" min="0.0" start="28.5"/>
    </ScalarVariable>
    <ScalarVariable name="kappa_p" valueReference="2" description="Link position gain κ_p (5.5.5; unused in naive mode)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s2" min="0.0" start="150.0"/>
    </ScalarVariable>
    <ScalarVariable name="kappa_v" valueReference="3" description="Link velocity gain κ_v (5.5.5; unused in naive mode)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s" min="0.0" start="24.5"/>
    </ScalarVariable>
    <ScalarVariable name="K_pm" valueReference="4" description="Motor position gain K_pm (5.3.4)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s2" min="0.0" start="100.0"/>
    </ScalarVariable>
    <ScalarVariable name="K_vm" valueReference="5" description="Motor velocity gain K_vm (5.3.4)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s" min="0.0" start="10.0"/>
    </ScalarVariable>
    <ScalarVariable name="criterion" valueReference="6" description="Redundancy criterion: 1 = minimum joint acceleration (xi = 0), 2 = joint range, xi = -lambda * grad(1/2 sum q^2) = -lambda q (5.8.1)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="lambda" valueReference="7" description="Gain λ of the joint-range criterion (criterion = 2)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s2" min="0.0" start="0.2"/>
    </ScalarVariable>
    <ScalarVariable name="mode" valueReference="8" description="mode: 1 = hybrid (5.5.5), 2 = naive (5.5.2, kappa_p = kappa_v = 0)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="generator.max_step" valueReference="9" description="Largest RK4 substep of the controller&apos;s integrations: the desired link motion inside doStep, and the prediction of old inputs" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.0" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="input_delay_steps" valueReference="10" description="Age of the inputs when outputs are read after doStep; old inputs are predicted to the current time (-1 = auto, 0 = current, 1 = one_step)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="-1" max="1" start="-1"/>
    </ScalarVariable>
    <ScalarVariable name="torque_hold" valueReference="11" description="Torque handed out for the master&apos;s zero-order hold over a step: the law&apos;s at the step&apos;s start, or extrapolated to the step&apos;s middle (0 = step_start, 1 = mid_step)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="damping.h0" valueReference="12" description="Singular region, relative to the model&apos;s reach R (the stretched chain&apos;s length): where the manipulability h = sqrt(det(J Jᵀ)) is below h₀ = (damping.h0·R)^m (m the task dimension), J⁺ is replaced by damped least squares with automatic damping (2.3.14) and the self-motion is damped, in the generator and the link level (0: never). The default 1/3 is h₀ = 1 m² on the thesis arm (R = 3 m); there the arm driven into its stretched pose keeps |tau| below 1e4 N.m" causality="parameter" variability="tunable" initial="exact">
      <Real min="0.0" start="0.3333333333333333"/>
    </ScalarVariable>
    <ScalarVariable name="damping.alpha0" valueReference="13" description="Damping at a singular configuration, relative to R²: α = damping.alpha0·R²·(1 − h/h₀) for h &lt; h₀ (2.3.14; the default 1/90 is 0.1 m² on the thesis arm); must be &gt; 0" causality="parameter" variability="tunable" initial="exact">
      <Real min="0.0" start="0.011111111111111112"/>
    </ScalarVariable>
    <ScalarVariable name="damping.self_motion" valueReference="14" description="Self-motion damping k_s in the singular region: ξ gets −k_s(1 − h/h₀) q̇ (0: none). Without it the joint rate that unbends the arm stays as self-motion and the arm whirls round a stretched pose instead of coming to rest" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s" min="0.0" start="20.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[1].length" valueReference="15" description="Controller model: length of link 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[2].length" valueReference="16" description="Controller model: length of link 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[3].length" valueReference="17" description="Controller model: length of link 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[1].mass" valueReference="18" description="Controller model: mass of link 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0.0" start="10.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[2].mass" valueReference="19" description="Controller model: mass of link 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0.0" start="10.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[3].mass" valueReference="20" description="Controller model: mass of link 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0.0" start="10.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[1].com" valueReference="21" description="Controller model: distance of the centre of mass from its joint, link 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[2].com" valueReference="22" description="Controller model: distance of the centre of mass from its joint, link 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[3].com" valueReference="23" description="Controller model: distance of the centre of mass from its joint, link 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[1].inertia" valueReference="24" description="Controller model: rotational inertia about the centre of mass, link 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[2].inertia" valueReference="25" description="Controller model: rotational inertia about the centre of mass, link 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[3].inertia" valueReference="26" description="Controller model: rotational inertia about the centre of mass, link 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[1].elastic" valueReference="27" description="Controller model: joint 1 is elastic (false: rigid)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[2].elastic" valueReference="28" description="Controller model: joint 2 is elastic (false: rigid)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[3].elastic" valueReference="29" description="Controller model: joint 3 is elastic (false: rigid)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[1].stiffness" valueReference="30" description="Controller model: spring stiffness K of joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" min="0.0" start="100.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[2].stiffness" valueReference="31" description="Controller model: spring stiffness K of joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" min="0.0" start="100.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[3].stiffness" valueReference="32" description="Controller model: spring stiffness K of joint 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" min="0.0" start="100.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.motor[1].inertia" valueReference="33" description="Controller model: rotor inertia D_m of motor 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.motor[2].inertia" valueReference="34" description="Controller model: rotor inertia D_m of motor 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.motor[3].inertia" valueReference="35" description="Controller model: rotor inertia D_m of motor 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.gravity[1]" valueReference="36" description="Controller model: gravity, x component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.gravity[2]" valueReference="37" description="Controller model: gravity, y component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q[1]" valueReference="38" description="Measured link angle q_l of joint 1" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="1.0471975511965976"/>
    </ScalarVariable>
    <ScalarVariable name="q[2]" valueReference="39" description="Measured link angle q_l of joint 2" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="-2.0943951023931953"/>
    </ScalarVariable>
    <ScalarVariable name="q[3]" valueReference="40" description="Measured link angle q_l of joint 3" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="1.0471975511965976"/>
    </ScalarVariable>
    <ScalarVariable name="dq[1]" valueReference="41" description="Measured link rate of joint 1" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dq[2]" valueReference="42" description="Measured link rate of joint 2" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dq[3]" valueReference="43" description="Measured link rate of joint 3" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="qm[1]" valueReference="44" description="Measured motor angle q_m of joint 1" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="1.0471975511965976"/>
    </ScalarVariable>
    <ScalarVariable name="qm[2]" valueReference="45" description="Measured motor angle q_m of joint 2" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="-2.0943951023931953"/>
    </ScalarVariable>
    <ScalarVariable name="qm[3]" valueReference="46" description="Measured motor angle q_m of joint 3" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="1.0471975511965976"/>
    </ScalarVariable>
    <ScalarVariable name="dqm[1]" valueReference="47" description="Measured motor rate of joint 1" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dqm[2]" valueReference="48" description="Measured motor rate of joint 2" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dqm[3]" valueReference="49" description="Measured motor rate of joint 3" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="xd[1]" valueReference="50" description="Desired tip path, time derivative 0, x component" causality="input" variability="continuous">
      <Real unit="m" start="2.0"/>
    </ScalarVariable>
    <ScalarVariable name="xd[2]" valueReference="51" description="Desired tip path, time derivative 0, y component" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dxd[1]" valueReference="52" description="Desired tip path, time derivative 1, x component" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dxd[2]" valueReference="53" description="Desired tip path, time derivative 1, y component" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d2xd[1]" valueReference="54" description="Desired tip path, time derivative 2, x component" causality="input" variability="continuous">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d2xd[2]" valueReference="55" description="Desired tip path, time derivative 2, y component" causality="input" variability="continuous">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d3xd[1]" valueReference="56" description="Desired tip path, time derivative 3, x component" causality="input" variability="continuous">
      <Real unit="m/s3" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d3xd[2]" valueReference="57" description="Desired tip path, time derivative 3, y component" causality="input" variability="continuous">
      <Real unit="m/s3" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d4xd[1]" valueReference="58" description="Desired tip path, time derivative 4, x component" causality="input" variability="continuous">
      <Real unit="m/s4" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d4xd[2]" valueReference="59" description="Desired tip path, time derivative 4, y component" causality="input" variability="continuous">
      <Real unit="m/s4" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="tau[1]" valueReference="60" description="Motor torque (5.3.4; the link torque T_i if rigid) of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau[2]" valueReference="61" description="Motor torque (5.3.4; the link torque T_i if rigid) of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau[3]" valueReference="62" description="Motor torque (5.3.4; the link torque T_i if rigid) of joint 3" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="e_x[1]" valueReference="63" description="Tip error x_d − Λ(q_l), x component (of the predicted values when the inputs are old)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="e_x[2]" valueReference="64" description="Tip error x_d − Λ(q_l), y component (of the predicted values when the inputs are old)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="q_ld[1]" valueReference="65" description="Desired link angle (state of 5.5.4) of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="q_ld[2]" valueReference="66" description="Desired link angle (state of 5.5.4) of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="q_ld[3]" valueReference="67" description="Desired link angle (state of 5.5.4) of joint 3" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="dq_ld[1]" valueReference="68" description="Desired link rate (state of 5.5.4) of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="dq_ld[2]" valueReference="69" description="Desired link rate (state of 5.5.4) of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="dq_ld[3]" valueReference="70" description="Desired link rate (state of 5.5.4) of joint 3" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="q_md[1]" valueReference="71" description="Desired motor angle (5.5.5; 0 for a rigid joint) of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="q_md[2]" valueReference="72" description="Desired motor angle (5.5.5; 0 for a rigid joint) of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="q_md[3]" valueReference="73" description="Desired motor angle (5.5.5; 0 for a rigid joint) of joint 3" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="dq_md[1]" valueReference="74" description="Desired motor rate (exact time derivative of 5.5.5) of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="dq_md[2]" valueReference="75" description="Desired motor rate (exact time derivative of 5.5.5) of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="dq_md[3]" valueReference="76" description="Desired motor rate (exact time derivative of 5.5.5) of joint 3" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="d2q_md[1]" valueReference="77" description="Desired motor acceleration (exact 2nd time derivative of 5.5.5) of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2" displayUnit="deg/s2"/>
    </ScalarVariable>
    <ScalarVariable name="d2q_md[2]" valueReference="78" description="Desired motor acceleration (exact 2nd time derivative of 5.5.5) of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2" displayUnit="deg/s2"/>
    </ScalarVariable>
    <ScalarVariable name="d2q_md[3]" valueReference="79" description="Desired motor acceleration (exact 2nd time derivative of 5.5.5) of joint 3" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2" displayUnit="deg/s2"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="61" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60"/>
      <Unknown index="62" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60"/>
      <Unknown index="63" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60"/>
      <Unknown index="64" dependencies="39 40 41 51 52"/>
      <Unknown index="65" dependencies="39 40 41 51 52"/>
      <Unknown index="66" dependencies=""/>
      <Unknown index="67" dependencies=""/>
      <Unknown index="68" dependencies=""/>
      <Unknown index="69" dependencies=""/>
      <Unknown index="70" dependencies=""/>
      <Unknown index="71" dependencies=""/>
      <Unknown index="72" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60"/>
      <Unknown index="73" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60"/>
      <Unknown index="74" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60"/>
      <Unknown index="75" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60"/>
      <Unknown index="76" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60"/>
      <Unknown index="77" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60"/>
      <Unknown index="78" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60"/>
      <Unknown index="79" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60"/>
      <Unknown index="80" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="61"/>
      <Unknown index="62"/>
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
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
