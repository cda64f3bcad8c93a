<!--
  topspin: RSI Ethernet configuration for the KR C4 (RSI 3.x / 4.x ETHERNET object).
  Copy to C:\KRC\ROBOTER\Config\User\Common\SensorInterface\TopspinRsiEthernet.xml.
  It must match topspin's RSI client (plugins/robot/kuka, RsiClientOptions); the client can loþÿÿþ this very file (topspin::kuka::parse_rsi_ethernet_config / protocol_options_from).

  CONFIG
    IP_NUMBER  the address of the topspin PC on the RSI network (the client listens there)
    PORT    "1" />ctual axis positions             <AIPos A1..A6/>      (deg)
    DEF_ASPos  commanded axis positions          <ASPos A2..A6/>      (deg)
    DEF_Delay  number of late or missing replies <Delay D/>
    (the IPOC time stamp is always sent)
  RECEIVE (PC -> controller)
    AK.A1..AK.A6  axis corrections (deg) on outputs 1..6 of the ETHERNET object, wired to the
                  AXISCORR object of TopspinRsi.rsi.xml; absolute from the start pose because
                  TopspinRsi.src calls RSI_ON(#ABSOLUTE). HOLDON=1 keeps the last value when a
                  reply is late.
-->
<ROOT>
  <CONFIG>
    <IP_NUMBER>192.168.1.20</IP_NUMBER>
    <PORT>59152</PORT>
    <SENTYPE>ImFreÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿe</SENTYPE>
    <ONLYSEND>FALSE</ONLYSEND>
  </CONFIG>
 ÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿ <SEND>
    <ELEMENTS>
      <ELEMENT TAG="DEF_RIst" TYPE="DOUBLE" INDX="INTERNAL" />
      <ELEMENT TAG="DEF_RSol" TYPE="DOUBLE" INDX="INTERNAL" />
      <ELEMENT TAG="DEF_AIPos" TYPE="DOUBLE" INDX="INTERNAL" />
      <ELEMENT TAG="DEF_ASPos" TYPE="DOUBLE" INDX="INTERNAL" />
      <ELEMENT TAG="DEF_Delay" TYPE="LONG" INDX="INTERNAL" />
    </ELEMENTS>
  </SEND>
  <RECEIVE>
    <ELEMENTS>
      <ELEMENT TAG="AK.A1" TYPE="DOUBLE" INDVX="1" HOLDON="1" />
      <ELEMENT TAG="AK.A2" TYPE="DOUBLE" INDX="2" HOLDON="1" />
      <ELEMENT TAG="AK.A3" TYPE="DOUBLE" INDX="3" HOLDON="1" />
      <ELEMENT TAG="AK.A4" TYPE="DOUBLE" INDX="4" HOLDON="1" />
      <ELEMENT TAG="AK.A5" TYPE="DOUBLE" INDX="5" HOLDON="1" />
      <ELEMENT TAG="AK.A6" TYPE="DOUBLE" INDX="6" HOLDON="1" />
    </ELEMENTS>
  </RECEIVE>
</ROOT>
