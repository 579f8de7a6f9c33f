<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="CartesianTrajectory"
  guid="{429ba59c-8393-5f19-882a-9d5a6c8b15aa}"
  description="Desired tip path (line, ramped ellipse, circle) with exact 1st-4th time derivatives"
  author="The flexarm developers"
  version="0.1.0"
  copyright="Copyright (c) 2026 the flexarm developers"
  license="MIT OR Apache-2.0"
  generationTool="flexarm 0.1.0"
  generationDateAndTime="2026-12-15T00:00:00Z"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="CartesianTrajectory"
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
    <Unit name="s">
      <BaseUnit s="1"/>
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
    <ScalarVariable name="shape" valueReference="0" description="Path (1 = line, 2 = ellipse, 3 = circle)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="3" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="timing_law" valueReference="1" description="Timing law of the line and of the ellipse&apos;s rate ramps (1 = nonic, 2 = quintic)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="duration" valueReference="2" description="Duration T of the motion, from the experiment&apos;s start time (fmi2SetupExperiment startTime); the path holds its end afterwards" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.0" start="4.0"/>
    </ScalarVariable>
    <ScalarVariable name="line.start[1]" valueReference="3" description="Line: start point, x component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="2.0"/>
    </ScalarVariable>
    <ScalarVariable name="line.start[2]" valueReference="4" description="Line: start point, y component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="line.end[1]" valueReference="5" description="Line: end point, x component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="line.end[2]" valueReference="6" description="Line: end point, y component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="ellipse.center[1]" valueReference="7" description="Ellipse: centre, x component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.6"/>
    </ScalarVariable>
    <ScalarVariable name="ellipse.center[2]" valueReference="8" description="Ellipse: centre, y component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="ellipse.semi_axis[1]" valueReference="9" description="Ellipse: semi-axis along, x component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="ellipse.semi_axis[2]" valueReference="10" description="Ellipse: semi-axis along, y component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.25"/>
    </ScalarVariable>
    <ScalarVariable name="ellipse.start_angle" valueReference="11" description="Ellipse: angle φ(0) of the start point (at the experiment&apos;s start), x = c + (a cos φ, b sin φ)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="ellipse.clockwise" valueReference="12" description="Ellipse: travel clockwise" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="ellipse.loops" valueReference="13" description="Ellipse: number of turns within the duration" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0.0" start="2.0"/>
    </ScalarVariable>
    <ScalarVariable name="ellipse.ramp" valueReference="14" description="Ellipse: the phase rate ramps up over this time and down over the last (timing law), constant between" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="circle.center[1]" valueReference="15" description="Circle (4.7.2): centre, x component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.5"/>
    </ScalarVariable>
    <ScalarVariable name="circle.center[2]" valueReference="16" description="Circle (4.7.2): centre, y component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="circle.radius" valueReference="17" description="Circle: radius" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0" start="0.7071067811865476"/>
    </ScalarVariable>
    <ScalarVariable name="circle.omega" valueReference="18" description="Circle: angular rate ω; x = c + r(cos(ωt + ψ), −sin(ωt + ψ)), t from the experiment&apos;s start, clockwise for ω &gt; 0" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" displayUnit="deg/s" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="circle.phase" valueReference="19" description="Circle: phase ψ" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="-0.7853981633974483"/>
    </ScalarVariable>
    <ScalarVariable name="xd[1]" valueReference="20" description="desired tip position, x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="xd[2]" valueReference="21" description="desired tip position, y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="dxd[1]" valueReference="22" description="its 1st time derivative, x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="dxd[2]" valueReference="23" description="its 1st time derivative, y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="d2xd[1]" valueReference="24" description="its 2nd time derivative, x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="d2xd[2]" valueReference="25" description="its 2nd time derivative, y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="d3xd[1]" valueReference="26" description="its 3rd time derivative, x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s3"/>
    </ScalarVariable>
    <ScalarVariable name="d3xd[2]" valueReference="27" description="its 3rd time derivative, y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s3"/>
    </ScalarVariable>
    <ScalarVariable name="d4xd[1]" valueReference="28" description="its 4th time derivative, x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s4"/>
    </ScalarVariable>
    <ScalarVariable name="d4xd[2]" valueReference="29" description="its 4th time derivative, y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s4"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies=""/>
      <Unknown index="28" dependencies=""/>
      <Unknown index="29" dependencies=""/>
      <Unknown index="30" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
      <Unknown index="29"/>
      <Unknown index="30"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
