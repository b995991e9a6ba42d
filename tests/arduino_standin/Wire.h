// SPDX-License-Identifier: MIT
// COMPILE-CHECK STAND-IN, NOT AN ARDUINO CORE (see README.md): the TwoWire interface with the signatures of the
// official Arduino cores' Wire.h (ArduinoCore-avr, -sam, -samd: TwoWire : public Stream; endTransmission returns
// 0 success, 1 data too long, 2 NACK on address, 3 NACK on data, 4 other error, 5 timeout; requestFrom returns
// the bytes received). Declarations only.
#ifndef ORIENT_STANDIN_WIRE_H
#define ORIENT_STANDIN_WIRE_H

#include "Arduino.h"

#define BUFFER_LENGTH 32
#define WIRE_HAS_END 1

class TwoWire : public Stream {
public:
    TwoWire();
    void begin();
    void begin(uint8_t address);
    void begin(int address);
    void end();
    void setClock(uint32_t clock);
    void beginTransmission(uint8_t address);
    void beginTransmission(int address);
    uint8_t endTransmission(void);
    uint8_t endTransmission(uint8_t sendStop);
    uint8_t requestFrom(uint8_t address, uint8_t quantity);
    uint8_t requestFrom(uint8_t address, uint8_t quantity, uint8_t sendStop);
    uint8_t requestFrom(uint8_t address, uint8_t quantity, uint32_t iaddress, uint8_t isize, uint8_t sendStop);
    uint8_t requestFrom(int address, int quantity);
    uint8_t requestFrom(int address, int quantity, int sendStop);
    size_t write(uint8_t data) override;
    size_t write(const uint8_t *data, size_t quantity) override;
    int available(void) override;
    int read(void) override;
    int peek(void) override;
    void flush(void);
    void onReceive(void (*)(int));
    void onRequest(void (*)(void));
    using Print::write;
};

extern TwoWire Wire;

#endif
