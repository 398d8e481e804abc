<!--
  Shadow-style right hand for ltc (rapier3d), written from the facts of the OpenAI / Gymnasium-Robotics
  Shadow Hand model (Bi-DexHands assets/mjcf/open_ai_assets/hand/robot.xml + shared.xml):
  26 bodies (the hand mount is merged into the forearm, as IsaacGym's collapse_fixed_joints does),
  24 hinge joints, 20 position actuators, primitive collision shapes.

  Frame: the root body is the forearm, posed in the *actor* frame of Bi-DexHands, i.e. under the mount
  rotation R_mount = Rx(90 deg) * Rz(180 deg) (quat w,x,y,z = 0 0 0.7071068 -0.7071068) and 0.01 m
  below the actor origin (the mount-to-forearm offset 0 0.01 0 rotated by R_mount). With an identity
  actor pose the fingers point along -y, the palm faces +z, the thumb is on the -x side.

  Differences from the source model, on purpose:
  - one file, no nested <include> (rapier3d-mjcf 0.36 loads nested includes empty);
  - the hand mount (0.1 kg) and forearm (4 kg) are one body with the combined inertia (forearm inertia rotated by
    its inertial quat 0.982 -0.016 0 -0.188, then both shifted to the joint centre of mass);
  - the forearm's convex mesh is replaced by a capsule of radius 0.068 m spanning z = 0.04 .. 0.268;
  - the four length-limited DIP tendons (0.00705 q(J0) - 0.00805 q(J1) in [-0.001, 0.001]) are written
    as exact linear couplings q(J0) = 1.1418 q(J1) (<equality><joint>), which rapier's multibody
    enforces as a DoF coupling; MuJoCo's tendon leaves +-0.14 rad of slack around that line;
  - no visual meshes; sites mark the fingertips (26 mm along each distal link, thumb 27.5 mm).
-->
<mujoco model="ltc_shadow_hand">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0083333333" gravity="0 0 -9.81"/>

  <default>
    <default class="robot0:asset_class">
      <joint type="hinge" limited="true" damping="0.1" armature="0.001" frictionloss="0.001" margin="0.01"/>
      <geom friction="1 0.005 0.001" condim="3" margin="0.0005" contype="1" conaffinity="0"/>
      <position ctrllimited="true" forcelimited="true" kp="1"/>
    </default>
    <default class="robot0:wrist">
      <joint type="hinge" limited="true" damping="0.5" armature="0.005" frictionloss="0.001" margin="0.01"/>
    </default>
  </default>

  <worldbody>
    <body name="robot0:forearm" childclass="robot0:asset_class" pos="0 0 -0.01" quat="0 0 0.70710678 -0.70710678">
      <freejoint name="robot0:base"/>
      <inertial pos="0.00097561 -0.00219512 0.28292683" mass="4.1"
                fullinertia="0.019211 0.0192025 0.0085089 -1.25318e-06 -4.33261e-05 -0.000304867"/>
      <geom name="robot0:C_forearm" type="capsule" size="0.068 0.046" pos="0 0.01 0.154"/>

      <body name="robot0:wrist" pos="0 0 0.256">
        <inertial pos="0.003 0 0.016" mass="0.3" diaginertia="0.001 0.001 0.001"/>
        <joint name="robot0:WRJ1" class="robot0:wrist" axis="0 1 0" range="-0.489 0.14"/>
        <geom name="robot0:C_wrist" type="capsule" size="0.015 0.01" quat="0.7071068 0.7071068 0 0"/>

        <body name="robot0:palm" pos="0 0 0.034">
          <inertial pos="0.006 0 0.036" mass="0.3" diaginertia="0.001 0.001 0.001"/>
          <joint name="robot0:WRJ0" class="robot0:wrist" axis="1 0 0" range="-0.698 0.489"/>
          <geom name="robot0:C_palm0" type="box" size="0.032 0.0111 0.049" pos="0.011 0 0.038"/>
          <geom name="robot0:C_palm1" type="box" size="0.011 0.0111 0.025" pos="-0.032 0 0.014"/>

          <!-- first finger -->
          <body name="robot0:ffknuckle" pos="0.033 0 0.095">
            <inertial pos="0 0 0" mass="0.008" diaginertia="1e-05 1e-05 1e-05"/>
            <joint name="robot0:FFJ3" axis="0 1 0" range="-0.349 0.349"/>
            <body name="robot0:ffproximal">
              <inertial pos="0 0 0.023" mass="0.014" diaginertia="1e-05 1e-05 1e-05"/>
              <joint name="robot0:FFJ2" axis="1 0 0" range="0 1.571"/>
              <geom name="robot0:C_ffproximal" type="capsule" size="0.01 0.0225" pos="0 0 0.0225"/>
              <body name="robot0:ffmiddle" pos="0 0 0.045">
                <inertial pos="0 0 0.011" mass="0.012" diaginertia="1e-05 1e-05 1e-05"/>
                <joint name="robot0:FFJ1" axis="1 0 0" range="0 1.571"/>
                <geom name="robot0:C_ffmiddle" type="capsule" size="0.00805 0.0125" pos="0 0 0.0125"/>
                <body name="robot0:ffdistal" pos="0 0 0.025">
                  <inertial pos="0 0 0.015" mass="0.01" diaginertia="1e-05 1e-05 1e-05"/>
                  <joint name="robot0:FFJ0" axis="1 0 0" range="0 1.571"/>
                  <geom name="robot0:C_ffdistal" type="capsule" size="0.00705 0.012" pos="0 0 0.012" condim="4"/>
                  <site name="robot0:S_fftip" pos="0 0 0.026" size="0.005"/>
                </body>
              </body>
            </body>
          </body>

          <!-- middle finger -->
          <body name="robot0:mfknuckle" pos="0.011 0 0.099">
            <inertial pos="0 0 0" mass="0.008" diaginertia="1e-05 1e-05 1e-05"/>
            <joint name="robot0:MFJ3" axis="0 1 0" range="-0.349 0.349"/>
            <body name="robot0:mfproximal">
              <inertial pos="0 0 0.023" mass="0.014" diaginertia="1e-05 1e-05 1e-05"/>
              <joint name="robot0:MFJ2" axis="1 0 0" range="0 1.571"/>
              <geom name="robot0:C_mfproximal" type="capsule" size="0.01 0.0225" pos="0 0 0.0225"/>
              <body name="robot0:mfmiddle" pos="0 0 0.045">
                <inertial pos="0 0 0.012" mass="0.012" diaginertia="1e-05 1e-05 1e-05"/>
                <joint name="robot0:MFJ1" axis="1 0 0" range="0 1.571"/>
                <geom name="robot0:C_mfmiddle" type="capsule" size="0.00805 0.0125" pos="0 0 0.0125"/>
                <body name="robot0:mfdistal" pos="0 0 0.025">
                  <inertial pos="0 0 0.015" mass="0.01" diaginertia="1e-05 1e-05 1e-05"/>
                  <joint name="robot0:MFJ0" axis="1 0 0" range="0 1.571"/>
                  <geom name="robot0:C_mfdistal" type="capsule" size="0.00705 0.012" pos="0 0 0.012" condim="4"/>
                  <site name="robot0:S_mftip" pos="0 0 0.026" size="0.005"/>
                </body>
              </body>
            </body>
          </body>

          <!-- ring finger -->
          <body name="robot0:rfknuckle" pos="-0.011 0 0.095">
            <inertial pos="0 0 0" mass="0.008" diaginertia="1e-05 1e-05 1e-05"/>
            <joint name="robot0:RFJ3" axis="0 1 0" range="-0.349 0.349"/>
            <body name="robot0:rfproximal">
              <inertial pos="0 0 0.023" mass="0.014" diaginertia="1e-05 1e-05 1e-05"/>
              <joint name="robot0:RFJ2" axis="1 0 0" range="0 1.571"/>
              <geom name="robot0:C_rfproximal" type="capsule" size="0.01 0.0225" pos="0 0 0.0225"/>
              <body name="robot0:rfmiddle" pos="0 0 0.045">
                <inertial pos="0 0 0.012" mass="0.012" diaginertia="1e-05 1e-05 1e-05"/>
                <joint name="robot0:RFJ1" axis="1 0 0" range="0 1.571"/>
                <geom name="robot0:C_rfmiddle" type="capsule" size="0.00805 0.0125" pos="0 0 0.0125"/>
                <body name="robot0:rfdistal" pos="0 0 0.025">
                  <inertial pos="0 0 0.015" mass="0.01" diaginertia="1e-05 1e-05 1e-05"/>
                  <joint name="robot0:RFJ0" axis="1 0 0" range="0 1.571"/>
                  <geom name="robot0:C_rfdistal" type="capsule" size="0.00705 0.012" pos="0 0 0.012" condim="4"/>
                  <site name="robot0:S_rftip" pos="0 0 0.026" size="0.005"/>
                </body>
              </body>
            </body>
          </body>

          <!-- little finger, on its metacarpal -->
          <body name="robot0:lfmetacarpal" pos="-0.017 0 0.044">
            <inertial pos="-0.014 0.001 0.014" mass="0.075" diaginertia="1e-05 1e-05 1e-05"/>
            <joint name="robot0:LFJ4" axis="0.5709765904396781 0 0.82096634107001" range="0 0.785"/>
            <geom name="robot0:C_lfmetacarpal" type="box" size="0.0095 0.0111 0.025" pos="-0.0165 0 0.01"/>
            <body name="robot0:lfknuckle" pos="-0.017 0 0.044">
              <inertial pos="0 0 0" mass="0.008" diaginertia="1e-05 1e-05 1e-05"/>
              <joint name="robot0:LFJ3" axis="0 1 0" range="-0.349 0.349"/>
              <body name="robot0:lfproximal">
                <inertial pos="0 0 0.023" mass="0.014" diaginertia="1e-05 1e-05 1e-05"/>
                <joint name="robot0:LFJ2" axis="1 0 0" range="0 1.571"/>
                <geom name="robot0:C_lfproximal" type="capsule" size="0.01 0.0225" pos="0 0 0.0225"/>
                <body name="robot0:lfmiddle" pos="0 0 0.045">
                  <inertial pos="0 0 0.012" mass="0.012" diaginertia="1e-05 1e-05 1e-05"/>
                  <joint name="robot0:LFJ1" axis="1 0 0" range="0 1.571"/>
                  <geom name="robot0:C_lfmiddle" type="capsule" size="0.00805 0.0125" pos="0 0 0.0125"/>
                  <body name="robot0:lfdistal" pos="0 0 0.025">
                    <inertial pos="0 0 0.015" mass="0.01" diaginertia="1e-05 1e-05 1e-05"/>
                    <joint name="robot0:LFJ0" axis="1 0 0" range="0 1.571"/>
                    <geom name="robot0:C_lfdistal" type="capsule" size="0.00705 0.012" pos="0 0 0.012" condim="4"/>
                    <site name="robot0:S_lftip" pos="0 0 0.026" size="0.005"/>
                  </body>
                </body>
              </body>
            </body>
          </body>

          <!-- thumb -->
          <body name="robot0:thbase" pos="0.034 -0.009 0.029" quat="0.9239556994702721 0 0.3824994972760097 0">
            <inertial pos="0 0 0" mass="0.01" diaginertia="1e-05 1e-05 1e-05"/>
            <joint name="robot0:THJ4" axis="0 0 -1" range="-1.047 1.047"/>
            <body name="robot0:thproximal">
              <inertial pos="0 0 0.017" mass="0.016" diaginertia="1e-05 1e-05 1e-05"/>
              <joint name="robot0:THJ3" axis="1 0 0" range="0 1.222"/>
              <geom name="robot0:C_thproximal" type="capsule" size="0.013 0.019" pos="0 0 0.019"/>
              <body name="robot0:thhub" pos="0 0 0.038">
                <inertial pos="0 0 0" mass="0.002" diaginertia="1e-05 1e-05 1e-05"/>
                <joint name="robot0:THJ2" axis="1 0 0" range="-0.209 0.209"/>
                <body name="robot0:thmiddle">
                  <inertial pos="0 0 0.016" mass="0.016" diaginertia="1e-05 1e-05 1e-05"/>
                  <joint name="robot0:THJ1" axis="0 1 0" range="-0.524 0.524"/>
                  <geom name="robot0:C_thmiddle" type="capsule" size="0.011 0.016" pos="0 0 0.016"/>
                  <body name="robot0:thdistal" pos="0 0 0.032">
                    <inertial pos="0 0 0.016" mass="0.016" diaginertia="1e-05 1e-05 1e-05"/>
                    <joint name="robot0:THJ0" axis="0 1 0" range="-1.571 0"/>
                    <geom name="robot0:C_thdistal" type="capsule" size="0.00918 0.013" pos="0 0 0.013" condim="4"/>
                    <site name="robot0:S_thtip" pos="0 0 0.0275" size="0.005"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- DIP coupling (stands in for the fixed tendons T_*J1c): q(J0) = 1.1418 q(J1). -->
  <equality>
    <joint name="robot0:E_FFJ1c" joint1="robot0:FFJ1" joint2="robot0:FFJ0" polycoef="0 1.1418 0 0 0"/>
    <joint name="robot0:E_MFJ1c" joint1="robot0:MFJ1" joint2="robot0:MFJ0" polycoef="0 1.1418 0 0 0"/>
    <joint name="robot0:E_RFJ1c" joint1="robot0:RFJ1" joint2="robot0:RFJ0" polycoef="0 1.1418 0 0 0"/>
    <joint name="robot0:E_LFJ1c" joint1="robot0:LFJ1" joint2="robot0:LFJ0" polycoef="0 1.1418 0 0 0"/>
  </equality>

  <!-- 20 position servos, in the action order of Bi-DexHands (bidexhands-facts section 6.3). -->
  <actuator>
    <position name="robot0:A_WRJ1" class="robot0:asset_class" joint="robot0:WRJ1" ctrlrange="-0.489 0.14" kp="5" forcerange="-4.785 4.785"/>
    <position name="robot0:A_WRJ0" class="robot0:asset_class" joint="robot0:WRJ0" ctrlrange="-0.698 0.489" kp="5" forcerange="-2.175 2.175"/>
    <position name="robot0:A_FFJ3" class="robot0:asset_class" joint="robot0:FFJ3" ctrlrange="-0.349 0.349" forcerange="-0.9 0.9"/>
    <position name="robot0:A_FFJ2" class="robot0:asset_class" joint="robot0:FFJ2" ctrlrange="0 1.571" forcerange="-0.9 0.9"/>
    <position name="robot0:A_FFJ1" class="robot0:asset_class" joint="robot0:FFJ1" ctrlrange="0 1.571" forcerange="-0.7245 0.7245"/>
    <position name="robot0:A_MFJ3" class="robot0:asset_class" joint="robot0:MFJ3" ctrlrange="-0.349 0.349" forcerange="-0.9 0.9"/>
    <position name="robot0:A_MFJ2" class="robot0:asset_class" joint="robot0:MFJ2" ctrlrange="0 1.571" forcerange="-0.9 0.9"/>
    <position name="robot0:A_MFJ1" class="robot0:asset_class" joint="robot0:MFJ1" ctrlrange="0 1.571" forcerange="-0.7245 0.7245"/>
    <position name="robot0:A_RFJ3" class="robot0:asset_class" joint="robot0:RFJ3" ctrlrange="-0.349 0.349" forcerange="-0.9 0.9"/>
    <position name="robot0:A_RFJ2" class="robot0:asset_class" joint="robot0:RFJ2" ctrlrange="0 1.571" forcerange="-0.9 0.9"/>
    <position name="robot0:A_RFJ1" class="robot0:asset_class" joint="robot0:RFJ1" ctrlrange="0 1.571" forcerange="-0.7245 0.7245"/>
    <position name="robot0:A_LFJ4" class="robot0:asset_class" joint="robot0:LFJ4" ctrlrange="0 0.785" forcerange="-0.9 0.9"/>
    <position name="robot0:A_LFJ3" class="robot0:asset_class" joint="robot0:LFJ3" ctrlrange="-0.349 0.349" forcerange="-0.9 0.9"/>
    <position name="robot0:A_LFJ2" class="robot0:asset_class" joint="robot0:LFJ2" ctrlrange="0 1.571" forcerange="-0.9 0.9"/>
    <position name="robot0:A_LFJ1" class="robot0:asset_class" joint="robot0:LFJ1" ctrlrange="0 1.571" forcerange="-0.7245 0.7245"/>
    <position name="robot0:A_THJ4" class="robot0:asset_class" joint="robot0:THJ4" ctrlrange="-1.047 1.047" forcerange="-2.3722 2.3722"/>
    <position name="robot0:A_THJ3" class="robot0:asset_class" joint="robot0:THJ3" ctrlrange="0 1.222" forcerange="-1.45 1.45"/>
    <position name="robot0:A_THJ2" class="robot0:asset_class" joint="robot0:THJ2" ctrlrange="-0.209 0.209" forcerange="-0.99 0.99"/>
    <position name="robot0:A_THJ1" class="robot0:asset_class" joint="robot0:THJ1" ctrlrange="-0.524 0.524" forcerange="-0.99 0.99"/>
    <position name="robot0:A_THJ0" class="robot0:asset_class" joint="robot0:THJ0" ctrlrange="-1.571 0" forcerange="-0.81 0.81"/>
  </actuator>
</mujoco>
