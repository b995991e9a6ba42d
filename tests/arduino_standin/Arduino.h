// SPDX-License-Identifier: MIT
// COMPILE-CHECK STAND-IN, NOT AN ARDUINO CORE (see README.md): declarations with the signatures of the Arduino
// core API (ArduinoCore-API / ArduinoCore-avr Arduino.h, Print.h, HardwareSerial.h) that Orient's Arduino
// package uses. No definitions: tests/arduino_standin/compile_check.sh only compiles and inspects symbols.
#ifndef ORIENT_STANDIN_ARDUINO_H
#define ORIENT_STANDIN_ARDUINO_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#ifdef __cplusplus
extern "C" {
#endif
void delay(unsigned long ms);
void delayMicroseconds(unsigned int us);
unsigned long millis(void);
unsigned long micros(void);
#ifdef __cplusplus
}

// Print (the subset used): text and numbers with a digit count, as in Print.h.
class Print {
public:
    virtual size_t write(uint8_t) = 0;
    virtual size_t write(const uint8_t *buffer, size_t size);
    size_t print(const char[]);
    size_t print(double, int = 2);
    size_t println(const char[]);
    size_t println(double, int = 2);
    size_t println(void);
};

class Stream : public Print {
public:
    virtual int available() = 0;
    virtual int read() = 0;
    virtual int peek() = 0;
};

class HardwareSerial : public Stream {
public:
    void begin(unsigned long baud);
    int available() override;
    int read() override;
    int peek() override;
    size_t write(uint8_t) override;
    using Print::write;
};
extern HardwareSerial Serial;

void setup(void);
void loop(void);
#endif

#endif
