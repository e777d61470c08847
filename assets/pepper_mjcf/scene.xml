<!-- Pepper in an empty room: floor, lights, an overview camera. People, sound
     sources and obstacles are added by pepper_mj.worlds.mujoco from a scene spec. -->
<mujoco model="pepper scene">
  <include file="pepper.xml"/>

  <option timestep="0.005" integrator="implicitfast"/>
  <statistic center="0.8 0 0.8" extent="3"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="200" elevation="-25" offwidth="1280" offheight="960"/>
    <!-- Software rasterisers (llvmpipe) pay per triangle and per pixel: no
         multisampling, 16 x 8 tessellation of spheres and capsules (default 28 x 16). -->
    <quality shadowsize="2048" offsamples="0" numslices="16" numstacks="8"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.85 0.88 0.92" rgb2="0.55 0.6 0.68" width="512" height="512"/>
    <texture type="2d" name="floor" builtin="checker" mark="edge" rgb1="0.72 0.7 0.66" rgb2="0.66 0.64 0.6"
             markrgb="0.5 0.5 0.5" width="300" height="300"/>
    <material name="floor" texture="floor" texuniform="true" texrepeat="2 2" reflectance="0"/>
  </asset>

  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true" diffuse="0.5 0.5 0.5"/>
    <!-- group 1: invisible to the sonar and occlusion rays (they look at groups 0 only) -->
    <!-- Collision treats every plane as infinite; the size only bounds the drawing.
         20 m covers every scene the spec allows; a 4 m grid step draws the plane
         with 100 quads (the look is the same: the texture repeats per metre). -->
    <geom name="floor" type="plane" size="20 20 4" material="floor" group="1"/>
    <camera name="overview" pos="-2.6 -2.6 3.2" xyaxes="0.707 -0.707 0 0.45 0.45 0.77" fovy="60"/>
  </worldbody>
</mujoco>
