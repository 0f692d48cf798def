# pyvisa-sim instrument definitions for tests/test_instruments_scpi.py (ours).
# Static answers: they test the SCPI dialogue of stretchcap.instruments.scpi, not physics.
# Result format +A,+B,+STATUS as the E4980A User's Guide documents for *TRG and :FETCh?;
# 9.9E37 is the meter's overflow value, STATUS +3 "signal source overloaded".
spec: "1.1"
devices:
  e4980a:
    eom:
      USB INSTR:
        q: "\n"
        r: "\n"
      GPIB INSTR:
        q: "\n"
        r: "\n"
    error: ERROR
    dialogues:
      - q: "*IDN?"
        r: "Keysight Technologies,E4980A,MY46618801,B.07.05"
      - q: "*TRG"
        r: "+5.01234E-11,+1.23400E-02,+0"
      - q: ":FETC?"
        r: "+5.01000E-11,+1.20000E-02,+0"
      - q: ":FUNC:IMP CPD"
      - q: ":FREQ 400"
      - q: ":VOLT 1"
      - q: ":APER SHOR,1"
      - q: ":TRIG:SOUR BUS"
      - q: ":INIT:CONT ON"
      - q: ":FUNC:IMP CSD"
      - q: ":FREQ 1000"
      - q: ":VOLT 0.5"
      - q: ":APER MED,4"
  e4980a_overflow:
    eom:
      USB INSTR:
        q: "\n"
        r: "\n"
      GPIB INSTR:
        q: "\n"
        r: "\n"
    error: ERROR
    dialogues:
      - q: "*IDN?"
        r: "Keysight Technologies,E4980A,MY46618802,B.07.05"
      - q: "*TRG"
        r: "+9.90000E+37,+9.90000E+37,+0"
      - q: ":FETC?"
        r: "+9.90000E+37,+9.90000E+37,+0"
      - q: ":FUNC:IMP CPD"
      - q: ":FREQ 400"
      - q: ":VOLT 1"
      - q: ":APER SHOR,1"
      - q: ":TRIG:SOUR BUS"
      - q: ":INIT:CONT ON"
      - q: ":FUNC:IMP CSD"
      - q: ":FREQ 1000"
      - q: ":VOLT 0.5"
      - q: ":APER MED,4"
  e4980a_status:
    eom:
      USB INSTR:
        q: "\n"
        r: "\n"
      GPIB INSTR:
        q: "\n"
        r: "\n"
    error: ERROR
    dialogues:
      - q: "*IDN?"
        r: "Agilent Technologies,E4980A,MY46618803,A.02.10"
      - q: "*TRG"
        r: "+5.01234E-11,+1.23400E-02,+3"
      - q: ":FETC?"
        r: "+0.00000E+00,+0.00000E+00,-1"
      - q: ":FUNC:IMP CPD"
      - q: ":FREQ 400"
      - q: ":VOLT 1"
      - q: ":APER SHOR,1"
      - q: ":TRIG:SOUR BUS"
      - q: ":INIT:CONT ON"
      - q: ":FUNC:IMP CSD"
      - q: ":FREQ 1000"
      - q: ":VOLT 0.5"
      - q: ":APER MED,4"
  hp4284a:
    eom:
      USB INSTR:
        q: "\n"
        r: "\n"
      GPIB INSTR:
        q: "\n"
        r: "\n"
    error: ERROR
    dialogues:
      - q: "*IDN?"
        r: "HEWLETT-PACKARD,4284A,0,REV01.20"
      - q: "*TRG"
        r: "+4.99000E-11,+1.10000E-02,+0,+0"
      - q: ":FETC?"
        r: "+4.99000E-11,+1.10000E-02,+0,+0"
      - q: ":FUNC:IMP CPD"
      - q: ":FREQ 400"
      - q: ":VOLT 1"
      - q: ":APER SHOR,1"
      - q: ":TRIG:SOUR BUS"
      - q: ":INIT:CONT ON"
      - q: ":FUNC:IMP CSD"
      - q: ":FREQ 1000"
      - q: ":VOLT 0.5"
      - q: ":APER MED,4"
  dmm:
    eom:
      USB INSTR:
        q: "\n"
        r: "\n"
      GPIB INSTR:
        q: "\n"
        r: "\n"
    error: ERROR
    dialogues:
      - q: "*IDN?"
        r: "KEITHLEY INSTRUMENTS INC.,MODEL 2000,1234567,A20"
resources:
  USB0::0x2A8D::0x2F01::MY46618801::INSTR:
    device: e4980a
  USB0::0x2A8D::0x2F01::MY46618802::INSTR:
    device: e4980a_overflow
  USB0::0x2A8D::0x2F01::MY46618803::INSTR:
    device: e4980a_status
  GPIB0::17::INSTR:
    device: hp4284a
  GPIB0::16::INSTR:
    device: dmm
