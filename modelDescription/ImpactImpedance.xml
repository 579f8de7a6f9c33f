<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="ImpactImpedance"
  guid="{e9c20401-0c4f-5fa8-bdd3-3e6cd6e9a82f}"
  description="Augmented simplified impedance control of a rigid redundant planar arm that uses its self-motion to minimise the impact force on a surface (Lin 1993, ch. 4)"
  author="The flexarm developers"
  version="0.1.0"
  copyright="Copyright (c) 2026 the flexarm developers"
  license="MIT OR Apache-2.0"
  generationTool="flexarm 0.1.0"
  generationDateAndTime="2026-12-15T00:00:00Z"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="ImpactImpedance"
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
    <Unit name="m/s3">
      <BaseUnit m="1" s="-3"/>
    </Unit>
    <Unit name="m/s4">
      <BaseUnit m="1" s="-4"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg/rad">
      <BaseUnit kg="1" rad="-1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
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
  <DefaultExperiment startTime="0.0" stopTime="2.8" tolerance="1e-8" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="K[1]" valueReference="0" description="Stiffness K of task coordinate 1 (tip x)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N/m" min="0.0" start="1000.0"/>
    </ScalarVariable>
    <ScalarVariable name="K[2]" valueReference="1" description="Stiffness K of task coordinate 2 (tip y)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N/m" min="0.0" start="1000.0"/>
    </ScalarVariable>
    <ScalarVariable name="K[3]" valueReference="2" description="Stiffness K of the self-motion coordinate z[1]" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N/m" min="0.0" start="28.1"/>
    </ScalarVariable>
    <ScalarVariable name="rho" valueReference="3" description="ρ: desired inertia M = ρ W⁻¹; 1 = the simplified law (4.6.3), otherwise the conventional impedance baseline (4.3.6)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="scale_with_rho" valueReference="4" description="true: K and B scaled by ρ with the inertia; false: K fixed (B follows from M and K)" causality="parameter" variability="tunable" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="surface.normal[1]" valueReference="5" description="Unit normal n of the surface used by the objective L = 1/(nᵀJD⁻¹Jᵀn), x component (as the plant&apos;s surface.normal: length 1)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="surface.normal[2]" valueReference="6" description="Unit normal n of the surface used by the objective L = 1/(nᵀJD⁻¹Jᵀn), y component (as the plant&apos;s surface.normal: length 1)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="damping.alpha0" valueReference="7" description="Largest damping α₀ of the inverse of J_a near a singularity (2.3.14), relative to the reach R (Σ link lengths): α₀R² is added to J_a J_aᵀ (1e-3 m² on the 3 m thesis arm); 0 = exact inverse" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" min="0.0" start="0.00011111111111111112"/>
    </ScalarVariable>
    <ScalarVariable name="damping.sigma0" valueReference="8" description="Damping starts below this smallest singular value of J_a, relative to the reach R (Σ link lengths): α = α₀R²(1 − σ_min/(σ₀R)) for σ_min &lt; σ₀R (σ₀R = 0.05 on the 3 m thesis arm)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" min="0.0" start="0.016666666666666666"/>
    </ScalarVariable>
    <ScalarVariable name="input_delay_steps" valueReference="9" description="Age of the inputs when outputs are read after doStep; old inputs are predicted to the current time (-1 = auto, 0 = current, 1 = one_step)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="-1" max="1" start="-1"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[1].length" valueReference="10" description="Controller model: length of link 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[1].mass" valueReference="11" description="Controller model: mass of link 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0.0" start="10.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[1].com" valueReference="12" description="Controller model: distance of the centre of mass from its joint, link 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[1].inertia" valueReference="13" description="Controller model: rotational inertia about the centre of mass, link 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.motor[1].inertia" valueReference="14" description="Controller model: rotor inertia D_m of motor 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[1].viscous" valueReference="15" description="Controller model: viscous friction of joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[1].coulomb" valueReference="16" description="Controller model: Coulomb friction torque of joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[2].length" valueReference="17" description="Controller model: length of link 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[2].mass" valueReference="18" description="Controller model: mass of link 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0.0" start="10.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[2].com" valueReference="19" description="Controller model: distance of the centre of mass from its joint, link 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[2].inertia" valueReference="20" description="Controller model: rotational inertia about the centre of mass, link 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.motor[2].inertia" valueReference="21" description="Controller model: rotor inertia D_m of motor 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[2].viscous" valueReference="22" description="Controller model: viscous friction of joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[2].coulomb" valueReference="23" description="Controller model: Coulomb friction torque of joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[3].length" valueReference="24" description="Controller model: length of link 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[3].mass" valueReference="25" description="Controller model: mass of link 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0.0" start="10.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[3].com" valueReference="26" description="Controller model: distance of the centre of mass from its joint, link 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.link[3].inertia" valueReference="27" description="Controller model: rotational inertia about the centre of mass, link 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.motor[3].inertia" valueReference="28" description="Controller model: rotor inertia D_m of motor 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[3].viscous" valueReference="29" description="Controller model: viscous friction of joint 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.joint[3].coulomb" valueReference="30" description="Controller model: Coulomb friction torque of joint 3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.friction.coulomb_velocity" valueReference="31" description="Controller model: velocity scale of the Coulomb friction smoothing" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" displayUnit="deg/s" min="0.0" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="model.gravity[1]" valueReference="32" description="Controller model: gravity, x component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="model.gravity[2]" valueReference="33" description="Controller model: gravity, y component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q[1]" valueReference="34" description="Measured angle of joint 1" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="1.0471975511965976"/>
    </ScalarVariable>
    <ScalarVariable name="q[2]" valueReference="35" description="Measured angle of joint 2" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="-2.0943951023931953"/>
    </ScalarVariable>
    <ScalarVariable name="q[3]" valueReference="36" description="Measured angle of joint 3" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="1.0471975511965976"/>
    </ScalarVariable>
    <ScalarVariable name="dq[1]" valueReference="37" description="Measured rate of joint 1" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dq[2]" valueReference="38" description="Measured rate of joint 2" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dq[3]" valueReference="39" description="Measured rate of joint 3" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="contact_force[1]" valueReference="40" description="Measured force of the surface on the tip, x component (used for ρ ≠ 1)" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="contact_force[2]" valueReference="41" description="Measured force of the surface on the tip, y component (used for ρ ≠ 1)" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="xd[1]" valueReference="42" description="Desired tip path, time derivative 0, x component" causality="input" variability="continuous">
      <Real unit="m" start="2.0"/>
    </ScalarVariable>
    <ScalarVariable name="xd[2]" valueReference="43" description="Desired tip path, time derivative 0, y component" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dxd[1]" valueReference="44" description="Desired tip path, time derivative 1, x component" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dxd[2]" valueReference="45" description="Desired tip path, time derivative 1, y component" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d2xd[1]" valueReference="46" description="Desired tip path, time derivative 2, x component" causality="input" variability="continuous">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d2xd[2]" valueReference="47" description="Desired tip path, time derivative 2, y component" causality="input" variability="continuous">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d3xd[1]" valueReference="48" description="Desired tip path, time derivative 3, x component" causality="input" variability="continuous">
      <Real unit="m/s3" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d3xd[2]" valueReference="49" description="Desired tip path, time derivative 3, y component" causality="input" variability="continuous">
      <Real unit="m/s3" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d4xd[1]" valueReference="50" description="Desired tip path, time derivative 4, x component" causality="input" variability="continuous">
      <Real unit="m/s4" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d4xd[2]" valueReference="51" description="Desired tip path, time derivative 4, y component" causality="input" variability="continuous">
      <Real unit="m/s4" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="tau[1]" valueReference="52" description="Joint torque 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau[2]" valueReference="53" description="Joint torque 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau[3]" valueReference="54" description="Joint torque 3" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="e_x[1]" valueReference="55" description="Tip error x_d − Λ(q), x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="e_x[2]" valueReference="56" description="Tip error x_d − Λ(q), y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="z[1]" valueReference="57" description="Self-motion coordinate z[1] = N_e ∂L/∂q (driven to 0)" causality="output" variability="continuous" initial="calculated">
      <Real unit="kg/rad"/>
    </ScalarVariable>
    <ScalarVariable name="L" valueReference="58" description="Normalized impulsive force L = 1/(nᵀ J D⁻¹ Jᵀ n) (4.6.2): the effective mass along n at the tip" causality="output" variability="continuous" initial="calculated">
      <Real unit="kg"/>
    </ScalarVariable>
    <ScalarVariable name="contact_angle" valueReference="59" description="Angle between the last link and the surface (0: parallel)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="cond_Ja" valueReference="60" description="Condition number of the augmented Jacobian J_a" causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="damping" valueReference="61" description="Damping α added to J_a J_aᵀ in its inverse, α₀R²(1 − σ_min/(σ₀R)) (0: exact inverse)" causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="53" dependencies="35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52"/>
      <Unknown index="54" dependencies="35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52"/>
      <Unknown index="55" dependencies="35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52"/>
      <Unknown index="56" dependencies="35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52"/>
      <Unknown index="57" dependencies="35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52"/>
      <Unknown index="58" dependencies="35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52"/>
      <Unknown index="59" dependencies="35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52"/>
      <Unknown index="60" dependencies="35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52"/>
      <Unknown index="61" dependencies="35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52"/>
      <Unknown index="62" dependencies="35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="53"/>
      <Unknown index="54"/>
      <Unknown index="55"/>
      <Unknown index="56"/>
      <Unknown index="57"/>
      <Unknown index="58"/>
      <Unknown index="59"/>
      <Unknown index="60"/>
      <Unknown index="61"/>
      <Unknown index="62"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
