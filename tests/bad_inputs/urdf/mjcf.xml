<mujoco model="arm">
  <worldbody>
    <body name="link1"><joint name="j1" type="hinge"/></body>
  </worldbody>
</mujoco>
