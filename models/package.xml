<?xml version="1.0"?>
<package format="2">
  <name>drake_hand</name>
  <version>0.1.0</version>
  <description>Models of the two-fingered, tendon-driven ToF hand (Lancaster et al., IROS 2022).</description>
  <maintainer email="dev@drake-hand.invalid">drake-hand developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
