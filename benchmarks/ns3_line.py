"""ns-3 3.44 for scale: N stations on a 100 m line beaconing at 10 Hz, 6 Mbps, 10 MHz (802.11p PHY).

The same setup as ``bench_network.py``'s "line" case and ``scenarios/line100.toml``: parked
stations evenly spread over 100 m, log-distance path loss (exponent 3), 20 dBm, broadcast UDP
beacons of 12 B payload (74 B on air with ns-3's 8 B LLC/SNAP) at 10 Hz from a random phase,
EDCA with QoS (AC_BE). Needs ``pip install ns3==3.44.post0`` (not a project dependency: only
this benchmark uses it). Usage::

    python benchmarks/ns3_line.py N SIMULATED_S [SEED]

Prints the set-up time and the simulation's wall time (``Simulator.Run``) and real-time factor.
"""

import sys
import time

from ns import ns  # type: ignore[import-not-found]

n = int(sys.argv[1])
sim_s = float(sys.argv[2])
seed = int(sys.argv[3]) if len(sys.argv) > 3 else 1

start = time.perf_counter()
ns.RngSeedManager.SetSeed(seed)
nodes = ns.NodeContainer()
nodes.Create(n)
wifi = ns.WifiHelper()
wifi.SetStandard(ns.WIFI_STANDARD_80211p)
wifi.SetRemoteStationManager(
    "ns3::ConstantRateWifiManager",
    "DataMode",
    ns.StringValue("OfdmRate6MbpsBW10MHz"),
    "ControlMode",
    ns.StringValue("OfdmRate6MbpsBW10MHz"),
    "NonUnicastMode",
    ns.StringValue("OfdmRate6MbpsBW10MHz"),
)
phy = ns.YansWifiPhyHelper()
channel = ns.YansWifiChannelHelper()
channel.SetPropagationDelay("ns3::ConstantSpeedPropagationDelayModel")
channel.AddPropagationLoss("ns3::LogDistancePropagationLossModel", "Exponent", ns.DoubleValue(3.0))
phy.SetChannel(channel.Create())
phy.Set("TxPowerStart", ns.DoubleValue(20.0))
phy.Set("TxPowerEnd", ns.DoubleValue(20.0))
mac = ns.WifiMacHelper()
mac.SetType("ns3::AdhocWifiMac", "QosSupported", ns.BooleanValue(True))
devices = wifi.Install(phy, mac, nodes)
positions = ns.ListPositionAllocator()
for i in range(n):
    positions.Add(ns.Vector(100.0 * i / max(1, n - 1), 0.0, 0.0))
mobility = ns.MobilityHelper()
mobility.SetPositionAllocator(positions)
mobility.SetMobilityModel("ns3::ConstantPositionMobilityModel")
mobility.Install(nodes)
stack = ns.InternetStackHelper()
stack.Install(nodes)
address = ns.Ipv4AddressHelper()
address.SetBase(ns.Ipv4Address("10.1.0.0"), ns.Ipv4Mask("255.255.0.0"))
address.Assign(devices)
# 74 B on air = 12 B payload + UDP 8 + IPv4 20 + MAC 28 + LLC 8 (ns-3): payload 10 B keeps 74 B
client = ns.UdpClientHelper(ns.InetSocketAddress(ns.Ipv4Address("255.255.255.255"), 9).ConvertTo())
client.SetAttribute("MaxPackets", ns.UintegerValue(1_000_000))
client.SetAttribute("Interval", ns.TimeValue(ns.Seconds(0.1)))
client.SetAttribute("PacketSize", ns.UintegerValue(12))
rng = ns.CreateObject[ns.UniformRandomVariable]()
for i in range(n):
    apps = client.Install(nodes.Get(i))
    apps.Start(ns.Seconds(rng.GetValue(0.0, 0.1)))
server = ns.UdpServerHelper(9)
server.Install(nodes).Start(ns.Seconds(0.0))
setup_s = time.perf_counter() - start
ns.Simulator.Stop(ns.Seconds(sim_s))
t0 = time.perf_counter()
ns.Simulator.Run()
run_s = time.perf_counter() - t0
ns.Simulator.Destroy()
print(
    f"ns3 n={n} sim_s={sim_s} setup_s={setup_s:.2f} run_s={run_s:.2f} "
    f"x_real_time={sim_s / run_s:.2f}"
)
