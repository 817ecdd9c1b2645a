<?xml version="1.0"?>
<!--
  Aether HAPS autopilot (runs inside JSBSim at the physics rate). SI units, angles in rad.

  SET-POINTS / SETTINGS (written by the wrapper; declared here with their defaults).
  NOTE: fdm.run_ic() resets these declared properties to the defaults below: write them
  AFTER run_ic() / trim.
    ap/engage                    0/1   0 = manual (fcs/*-cmd-norm, used for trimming), 1 = autopilot
    ap/airspeed-setpoint-mps     m/s   TRUE airspeed set-point
    ap/flight-path-setpoint-rad  rad   air-relative flight-path angle gamma, v_z = V sin(gamma)
    ap/heading-setpoint-rad      rad   compass heading psi (clockwise from north, 0..2 pi)
    ap/stall-margin              -     airspeed floor = margin x V_stall(rho, bank)   (1.15)
    ap/bank-limit-rad            rad   bank angle limit (0.2618 = 15 deg)
    ap/flight-path-limit-rad     rad   |gamma command| limit (0.14 = 8 deg)
    ap/alpha-limit-rad           rad   pitch command limited to gamma + alpha-limit (0.13 = 7.4 deg, CL 1.33)
    ap/airspeed-max-mps          m/s   airspeed ceiling (40)
    ap/accel-limit-mps2          m/s2  |commanded dV/dt| limit (0.25)
  FLAGS / DIAGNOSTICS (read by the wrapper):
    ap/stall-protection-active   0/1   airspeed set-point below margin x V_stall, floor in use
    ap/alpha-limit-active        0/1   pitch command clipped by the angle-of-attack limiter
    ap/bank-limit-active         0/1   heading loop asks for more bank than ap/bank-limit-rad
    ap/throttle-saturated        0/1   throttle demand at its top (incl. electrical limits) or at 0
    ap/throttle-saturated-high   0/1   throttle at its top (not enough power for the command)
    ap/speed-priority            0..1  1 = pitch controls airspeed only (power saturated/unavailable)
    ap/v-stall-mps, ap/v-min-mps, ap/airspeed-cmd-mps, ap/gamma-rad, ap/vt-mps, ap/bank-cmd-rad,
    ap/pitch-cmd-rad, ap/throttle-cmd-norm, ap/heading-error-rad ...

  STRUCTURE
    sensors: TAS V, rho, gamma = asin(hdot/V), dV/dt = (V - lag(V, 0.5 s))/0.5 s
    stall protection: V_stall = sqrt(2 m g n / (rho S CLmax)), n = 1/cos(phi);
                      V_cmd = min(max(V_sp, margin V_stall), V_max)
    TECS: dV/dt_cmd = clip(kv (V_cmd - V), +-a_max);  gamma_cmd = clip(gamma_sp, +-gamma_max)
      throttle = feed-forward [D_polar(V, rho, n) V + m g V (gamma_cmd + dVdt_cmd/g)] / (eta_p P_rated)
                 + PI( m g V/(eta_p P_rated) x [(gamma_cmd + dVdt_cmd/g) - (gamma + dVdt/g)] )
      pitch    = gamma_cmd + alpha_ff(CL_req) + PI( w (gamma_cmd - gamma) - (dVdt_cmd - dVdt)/g )
                 w = 1 - speed-priority; clipped at gamma + alpha-limit and +-0.3 rad
    attitude: elevator = -(PI(theta_cmd - theta) - kq (q - q_turn)) x gain-schedule
              aileron  =  (PI(phi_cmd - phi) - kp p) x gain-schedule
    heading:  phi_cmd = clip(atan(V k_psi wrap(psi_sp - psi) / g), +-bank-limit)
    bank command rate-limited to ap/bank-rate-limit-rad_sec (0.05 rad/s)
    yaw:      rudder = -(gain-schedule (kr (g sin(phi)/V - r) + kbeta beta) + k_ari aileron)
              (turn coordination + yaw damper + aileron-rudder interconnect)
    gain-schedule = clip(28 Pa / qbar, 0.5, 2)
-->
<system name="autopilot">

  <!-- ===== set-points and settings ===== -->
  <property value="0">      ap/engage </property>
  <property value="25.0">   ap/airspeed-setpoint-mps </property>
  <property value="0.0">    ap/flight-path-setpoint-rad </property>
  <property value="0.0">    ap/heading-setpoint-rad </property>
  <property value="1.15">   ap/stall-margin </property>
  <property value="0.2618"> ap/bank-limit-rad </property>
  <property value="0.05">   ap/bank-rate-limit-rad_sec </property>
  <property value="0.14">   ap/flight-path-limit-rad </property>
  <property value="0.13">   ap/alpha-limit-rad </property>
  <property value="40.0">   ap/airspeed-max-mps </property>
  <property value="0.25">   ap/accel-limit-mps2 </property>

  <!-- ===== airframe constants used by the feed-forwards (same values as the aero model) ===== -->
  <property value="75.0">   ap/const/mass-kg </property>
  <property value="25.0">   ap/const/wing-area-m2 </property>
  <property value="1.4">    ap/const/cl-max </property>
  <property value="0.015">  ap/const/cd0 </property>
  <property value="0.016753"> ap/const/k-induced </property>
  <property value="0.60">   ap/const/cl0 </property>
  <property value="5.70">   ap/const/cl-alpha </property>
  <property value="0.86">   ap/const/eta-prop </property>

  <!-- ===== gains ===== -->
  <property value="0.10">  ap/gains/speed-kv </property>     <!-- 1/s: dV/dt command per m/s error -->
  <property value="1.0">   ap/gains/thr-kp </property>       <!-- throttle PI on energy-rate error (in throttle units) -->
  <property value="0.15">  ap/gains/thr-ki </property>       <!-- 1/s -->
  <property value="1.0">   ap/gains/bal-kp </property>       <!-- rad pitch per rad energy-balance error -->
  <property value="0.10">  ap/gains/bal-ki </property>       <!-- 1/s -->
  <property value="2.0">   ap/gains/theta-kp </property>     <!-- rad elevator per rad pitch error -->
  <property value="0.3">   ap/gains/theta-ki </property>     <!-- 1/s -->
  <property value="1.0">   ap/gains/q-kd </property>         <!-- rad elevator per rad/s pitch rate -->
  <property value="0.08">  ap/gains/heading-k </property>    <!-- 1/s: turn rate command per rad heading error -->
  <property value="1.5">   ap/gains/phi-kp </property>       <!-- rad aileron per rad bank error -->
  <property value="0.05">  ap/gains/phi-ki </property>       <!-- 1/s -->
  <property value="0.5">   ap/gains/p-kd </property>         <!-- rad aileron per rad/s roll rate -->
  <property value="2.0">   ap/gains/r-kd </property>         <!-- rad rudder per rad/s yaw-rate error -->
  <property value="3.0">   ap/gains/beta-k </property>       <!-- rad rudder per rad sideslip -->
  <property value="0.5">   ap/gains/ari-k </property>        <!-- aileron-rudder interconnect, rad rudder per rad aileron -->

  <!-- ================================================================== -->
  <channel name="ap-sensors">

    <fcs_function name="ap/vt-mps">
      <function> <max> <value>1.0</value> <product> <property>velocities/vt-fps</property> <value>0.3048</value> </product> </max> </function>
    </fcs_function>

    <fcs_function name="ap/rho-kgm3">
      <function> <product> <property>atmosphere/rho-slugs_ft3</property> <value>515.3788</value> </product> </function>
    </fcs_function>

    <fcs_function name="ap/qbar-pa">
      <function> <product> <value>0.5</value> <property>ap/rho-kgm3</property> <property>ap/vt-mps</property> <property>ap/vt-mps</property> </product> </function>
    </fcs_function>

    <fcs_function name="ap/gamma-rad">
      <function>
        <asin>
          <max> <value>-0.9</value>
            <min> <value>0.9</value>
              <quotient> <product> <property>velocities/h-dot-fps</property> <value>0.3048</value> </product> <property>ap/vt-mps</property> </quotient>
            </min>
          </max>
        </asin>
      </function>
    </fcs_function>

    <lag_filter name="ap/vt-lag-mps">
      <input> ap/vt-mps </input>
      <c1> 2.0 </c1>
    </lag_filter>

    <fcs_function name="ap/vdot-mps2">
      <function> <product> <value>2.0</value> <difference> <property>ap/vt-mps</property> <property>ap/vt-lag-mps</property> </difference> </product> </function>
    </fcs_function>

    <fcs_function name="ap/load-factor">
      <function> <quotient> <value>1.0</value> <max> <value>0.5</value> <cos> <property>attitude/phi-rad</property> </cos> </max> </quotient> </function>
    </fcs_function>

    <fcs_function name="ap/gain-schedule">
      <function> <max> <value>0.5</value> <min> <value>2.0</value>
        <quotient> <value>28.0</value> <max> <value>1.0</value> <property>ap/qbar-pa</property> </max> </quotient>
      </min> </max> </function>
    </fcs_function>

    <!-- ===== stall protection ===== -->
    <fcs_function name="ap/v-stall-mps">
      <function>
        <sqrt>
          <quotient>
            <product> <value>2.0</value> <property>ap/const/mass-kg</property> <value>9.80665</value> <property>ap/load-factor</property> </product>
            <product> <max> <value>1.0e-4</value> <property>ap/rho-kgm3</property> </max> <property>ap/const/wing-area-m2</property> <property>ap/const/cl-max</property> </product>
          </quotient>
        </sqrt>
      </function>
    </fcs_function>

    <fcs_function name="ap/v-min-mps">
      <function> <product> <property>ap/stall-margin</property> <property>ap/v-stall-mps</property> </product> </function>
    </fcs_function>

    <fcs_function name="ap/airspeed-cmd-mps">
      <function>
        <min> <property>ap/airspeed-max-mps</property>
          <max> <property>ap/airspeed-setpoint-mps</property> <property>ap/v-min-mps</property> </max>
        </min>
      </function>
    </fcs_function>

    <switch name="ap/stall-protection-active">
      <default value="0"/>
      <test value="1"> ap/airspeed-setpoint-mps lt ap/v-min-mps </test>
    </switch>

  </channel>

  <!-- ================================================================== -->
  <channel name="ap-tecs">

    <fcs_function name="ap/vdot-cmd-mps2">
      <function>
        <max> <product> <value>-1</value> <property>ap/accel-limit-mps2</property> </product>
          <min> <property>ap/accel-limit-mps2</property>
            <product> <property>ap/gains/speed-kv</property>
              <difference> <property>ap/airspeed-cmd-mps</property> <property>ap/vt-mps</property> </difference>
            </product>
          </min>
        </max>
      </function>
    </fcs_function>

    <fcs_function name="ap/gamma-cmd-rad">
      <function>
        <max> <product> <value>-1</value> <property>ap/flight-path-limit-rad</property> </product>
          <min> <property>ap/flight-path-limit-rad</property> <property>ap/flight-path-setpoint-rad</property> </min>
        </max>
      </function>
    </fcs_function>

    <!-- specific total energy rate (rad): gamma + dV/dt / g -->
    <fcs_function name="ap/energy-rate-cmd">
      <function> <sum> <property>ap/gamma-cmd-rad</property> <quotient> <property>ap/vdot-cmd-mps2</property> <value>9.80665</value> </quotient> </sum> </function>
    </fcs_function>
    <fcs_function name="ap/energy-rate">
      <function> <sum> <property>ap/gamma-rad</property> <quotient> <property>ap/vdot-mps2</property> <value>9.80665</value> </quotient> </sum> </function>
    </fcs_function>
    <fcs_function name="ap/energy-rate-error">
      <function> <difference> <property>ap/energy-rate-cmd</property> <property>ap/energy-rate</property> </difference> </function>
    </fcs_function>

    <!-- throttle per rad of specific energy rate: m g V / (eta_p P_rated) -->
    <fcs_function name="ap/throttle-per-rad">
      <function>
        <quotient>
          <product> <property>ap/const/mass-kg</property> <value>9.80665</value> <property>ap/vt-mps</property> </product>
          <product> <property>ap/const/eta-prop</property> <property>systems/electrical/rated-shaft-power-w</property> </product>
        </quotient>
      </function>
    </fcs_function>

    <fcs_function name="ap/cl-required">
      <function>
        <quotient>
          <product> <property>ap/load-factor</property> <property>ap/const/mass-kg</property> <value>9.80665</value> </product>
          <product> <max> <value>0.5</value> <property>ap/qbar-pa</property> </max> <property>ap/const/wing-area-m2</property> </product>
        </quotient>
      </function>
    </fcs_function>

    <!-- level-flight throttle from the drag polar + climb/acceleration term -->
    <fcs_function name="ap/throttle-ff">
      <function>
        <sum>
          <quotient>
            <product>
              <property>ap/qbar-pa</property> <property>ap/const/wing-area-m2</property> <property>ap/vt-mps</property>
              <sum> <property>ap/const/cd0</property>
                <product> <property>ap/const/k-induced</property> <property>ap/cl-required</property> <property>ap/cl-required</property> </product>
              </sum>
            </product>
            <product> <property>ap/const/eta-prop</property> <property>systems/electrical/rated-shaft-power-w</property> </product>
          </quotient>
          <product> <property>ap/throttle-per-rad</property> <property>ap/energy-rate-cmd</property> </product>
        </sum>
      </function>
    </fcs_function>

    <fcs_function name="ap/throttle-error-norm">
      <function> <product> <property>ap/throttle-per-rad</property> <property>ap/energy-rate-error</property> </product> </function>
    </fcs_function>

    <!-- anti-windup: -1 reset (disengaged), 1 hold (saturated in the direction of the error), 0 integrate.
         Uses last frame's ap/throttle-raw. -->
    <switch name="ap/throttle-trigger">
      <default value="0"/>
      <test value="-1"> ap/engage lt 0.5 </test>
      <test logic="AND" value="1">
        ap/throttle-saturated-high eq 1
        ap/throttle-error-norm gt 0
      </test>
      <test logic="AND" value="1">
        ap/throttle-raw lt 0
        ap/throttle-error-norm lt 0
      </test>
    </switch>

    <pid name="ap/throttle-pi">
      <input> ap/throttle-error-norm </input>
      <kp> ap/gains/thr-kp </kp>
      <ki> ap/gains/thr-ki </ki>
      <trigger> ap/throttle-trigger </trigger>
    </pid>

    <summer name="ap/throttle-raw">
      <input> ap/throttle-ff </input>
      <input> ap/throttle-pi </input>
    </summer>

    <fcs_function name="ap/throttle-cmd-norm">
      <function> <max> <value>0</value> <min> <value>1</value> <property>ap/throttle-raw</property> </min> </max> </function>
    </fcs_function>

    <switch name="ap/throttle-saturated-high">
      <default value="0"/>
      <test value="1"> systems/electrical/throttle-max-norm lt 0.001 </test>
      <test value="1"> ap/throttle-raw ge 1.0 </test>
      <test value="1"> ap/throttle-limited-request ge systems/electrical/throttle-max-norm </test>
    </switch>
    <fcs_function name="ap/throttle-limited-request">
      <function> <product> <property>ap/throttle-raw</property> <property>systems/electrical/power-available-norm</property> </product> </function>
    </fcs_function>

    <switch name="ap/throttle-saturated">
      <default value="0"/>
      <test value="1"> ap/throttle-saturated-high eq 1 </test>
      <test value="1"> ap/throttle-raw le 0.0 </test>
    </switch>

    <!-- speed priority when power cannot follow: throttle at the top and too slow,
         throttle at zero and too fast, or no power at all -->
    <switch name="ap/speed-priority-target">
      <default value="0"/>
      <test value="1"> systems/electrical/throttle-max-norm lt 0.02 </test>
      <test logic="AND" value="1">
        ap/throttle-saturated-high eq 1
        ap/energy-rate-error gt 0
      </test>
      <test logic="AND" value="1">
        ap/throttle-raw le 0.0
        ap/energy-rate-error lt 0
      </test>
    </switch>
    <lag_filter name="ap/speed-priority">
      <input> ap/speed-priority-target </input>
      <c1> 0.5 </c1>
    </lag_filter>

    <!-- energy balance: gamma vs speed -->
    <fcs_function name="ap/balance-error">
      <function>
        <difference>
          <product>
            <difference> <value>1.0</value> <property>ap/speed-priority</property> </difference>
            <difference> <property>ap/gamma-cmd-rad</property> <property>ap/gamma-rad</property> </difference>
          </product>
          <quotient>
            <difference> <property>ap/vdot-cmd-mps2</property> <property>ap/vdot-mps2</property> </difference>
            <value>9.80665</value>
          </quotient>
        </difference>
      </function>
    </fcs_function>

    <switch name="ap/pitch-trigger">
      <default value="0"/>
      <test value="-1"> ap/engage lt 0.5 </test>
      <test logic="AND" value="1">
        ap/alpha-limit-active eq 1
        ap/balance-error gt 0
      </test>
    </switch>

    <pid name="ap/balance-pi">
      <input> ap/balance-error </input>
      <kp> ap/gains/bal-kp </kp>
      <ki> ap/gains/bal-ki </ki>
      <trigger> ap/pitch-trigger </trigger>
    </pid>

    <fcs_function name="ap/alpha-ff-rad">
      <function>
        <max> <value>-0.10</value> <min> <value>0.12</value>
          <quotient>
            <difference> <property>ap/cl-required</property> <property>ap/const/cl0</property> </difference>
            <property>ap/const/cl-alpha</property>
          </quotient>
        </min> </max>
      </function>
    </fcs_function>

    <summer name="ap/pitch-cmd-raw-rad">
      <input> ap/gamma-cmd-rad </input>
      <input> ap/alpha-ff-rad </input>
      <input> ap/balance-pi </input>
    </summer>

    <fcs_function name="ap/pitch-max-rad">
      <function> <min> <value>0.30</value> <sum> <property>ap/gamma-rad</property> <property>ap/alpha-limit-rad</property> </sum> </min> </function>
    </fcs_function>

    <fcs_function name="ap/pitch-cmd-rad">
      <function> <max> <value>-0.30</value> <min> <property>ap/pitch-max-rad</property> <property>ap/pitch-cmd-raw-rad</property> </min> </max> </function>
    </fcs_function>

    <switch name="ap/alpha-limit-active">
      <default value="0"/>
      <test value="1"> ap/pitch-cmd-raw-rad gt ap/pitch-max-rad </test>
    </switch>

  </channel>

  <!-- ================================================================== -->
  <channel name="ap-pitch-attitude">

    <fcs_function name="ap/pitch-error-rad">
      <function> <difference> <property>ap/pitch-cmd-rad</property> <property>attitude/theta-rad</property> </difference> </function>
    </fcs_function>

    <switch name="ap/engage-reset">
      <default value="0"/>
      <test value="-1"> ap/engage lt 0.5 </test>
    </switch>

    <pid name="ap/pitch-pi">
      <input> ap/pitch-error-rad </input>
      <kp> ap/gains/theta-kp </kp>
      <ki> ap/gains/theta-ki </ki>
      <trigger> ap/engage-reset </trigger>
    </pid>

    <!-- body pitch rate of a steady coordinated turn: (g/V) sin(phi) tan(phi) -->
    <fcs_function name="ap/q-turn-rad_sec">
      <function>
        <product>
          <quotient> <value>9.80665</value> <property>ap/vt-mps</property> </quotient>
          <sin> <property>attitude/phi-rad</property> </sin>
          <tan> <property>attitude/phi-rad</property> </tan>
        </product>
      </function>
    </fcs_function>

    <fcs_function name="ap/elevator-cmd-norm">
      <function>
        <max> <value>-1</value> <min> <value>1</value>
          <product>
            <value>-2.8653</value>  <!-- 1 / 0.349 rad (20 deg) -->
            <property>ap/gain-schedule</property>
            <difference>
              <property>ap/pitch-pi</property>
              <product> <property>ap/gains/q-kd</property>
                <difference> <property>velocities/q-rad_sec</property> <property>ap/q-turn-rad_sec</property> </difference>
              </product>
            </difference>
          </product>
        </min> </max>
      </function>
    </fcs_function>

  </channel>

  <!-- ================================================================== -->
  <channel name="ap-lateral">

    <fcs_function name="ap/heading-error-rad">
      <function>
        <atan2>
          <sin> <difference> <property>ap/heading-setpoint-rad</property> <property>attitude/psi-rad</property> </difference> </sin>
          <cos> <difference> <property>ap/heading-setpoint-rad</property> <property>attitude/psi-rad</property> </difference> </cos>
        </atan2>
      </function>
    </fcs_function>

    <fcs_function name="ap/bank-cmd-raw-rad">
      <function>
        <atan>
          <quotient>
            <product> <property>ap/vt-mps</property> <property>ap/gains/heading-k</property> <property>ap/heading-error-rad</property> </product>
            <value>9.80665</value>
          </quotient>
        </atan>
      </function>
    </fcs_function>

    <fcs_function name="ap/bank-cmd-rad">
      <function>
        <max> <product> <value>-1</value> <property>ap/bank-limit-rad</property> </product>
          <min> <property>ap/bank-limit-rad</property> <property>ap/bank-cmd-raw-rad</property> </min>
        </max>
      </function>
    </fcs_function>

    <!-- gentle roll-in: bank command rate limited (ap/bank-rate-limit-rad_sec) -->
    <actuator name="ap/bank-cmd-smooth-rad">
      <input> ap/bank-cmd-rad </input>
      <rate_limit> ap/bank-rate-limit-rad_sec </rate_limit>
    </actuator>

    <fcs_function name="ap/bank-cmd-raw-abs">
      <function> <abs> <property>ap/bank-cmd-raw-rad</property> </abs> </function>
    </fcs_function>
    <switch name="ap/bank-limit-active">
      <default value="0"/>
      <test value="1"> ap/bank-cmd-raw-abs gt ap/bank-limit-rad </test>
    </switch>

    <fcs_function name="ap/roll-error-rad">
      <function> <difference> <property>ap/bank-cmd-smooth-rad</property> <property>attitude/phi-rad</property> </difference> </function>
    </fcs_function>

    <pid name="ap/roll-pi">
      <input> ap/roll-error-rad </input>
      <kp> ap/gains/phi-kp </kp>
      <ki> ap/gains/phi-ki </ki>
      <trigger> ap/engage-reset </trigger>
    </pid>

    <fcs_function name="ap/aileron-cmd-norm">
      <function>
        <max> <value>-1</value> <min> <value>1</value>
          <product>
            <value>2.8653</value>  <!-- 1 / 0.349 rad (20 deg) -->
            <property>ap/gain-schedule</property>
            <difference>
              <property>ap/roll-pi</property>
              <product> <property>ap/gains/p-kd</property> <property>velocities/p-rad_sec</property> </product>
            </difference>
          </product>
        </min> </max>
      </function>
    </fcs_function>

    <!-- turn coordination + yaw damper: r_cmd = g sin(phi) / V -->
    <fcs_function name="ap/yaw-rate-cmd-rad_sec">
      <function>
        <product>
          <quotient> <value>9.80665</value> <property>ap/vt-mps</property> </quotient>
          <sin> <property>attitude/phi-rad</property> </sin>
        </product>
      </function>
    </fcs_function>

    <fcs_function name="ap/rudder-cmd-norm">
      <function>
        <max> <value>-1</value> <min> <value>1</value>
          <product>
            <value>-2.2918</value>  <!-- -1 / 0.436 rad (25 deg); positive rudder = nose left -->
            <sum>
              <product>
                <property>ap/gain-schedule</property>
                <sum>
                  <product> <property>ap/gains/r-kd</property>
                    <difference> <property>ap/yaw-rate-cmd-rad_sec</property> <property>velocities/r-rad_sec</property> </difference>
                  </product>
                  <product> <property>ap/gains/beta-k</property> <property>aero/beta-rad</property> </product>
                </sum>
              </product>
              <!-- ARI: right aileron (+) gets right (nose-right = negative) rudder -->
              <product> <property>ap/gains/ari-k</property> <value>0.349</value> <property>ap/aileron-cmd-norm</property> </product>
            </sum>
          </product>
        </min> </max>
      </function>
    </fcs_function>

  </channel>
</system>
