// SPDX-License-Identifier: MIT
// OrientWire.cpp - orient_bus over Arduino's TwoWire (see OrientWire.h).
#include "OrientWire.h"

#include <Arduino.h>

namespace {

TwoWire &wire_of(void *handle)
{
    return *static_cast<TwoWire *>(handle);
}

// Discard whatever a failed read left in the receive buffer.
void drain(TwoWire &w)
{
    while (w.available() > 0) {
        (void)w.read();
    }
}

int wire_write_reg(void *handle, uint8_t addr, uint8_t reg, const uint8_t *data, size_t len)
{
    TwoWire &w = wire_of(handle);
    if (len > static_cast<size_t>(ORIENT_WIRE_MAX_WRITE)) {
        return ORIENT_ERANGE;
    }
    if (len > 0 && data == nullptr) {
        return ORIENT_EINVAL;
    }
    w.beginTransmission(addr);
    bool queued = w.write(reg) == 1;
    if (queued && len > 0) {
        queued = w.write(data, len) == len;
    }
    // endTransmission: 0 success, 1 data too long, 2 address NACK, 3 data NACK, 4 other, 5 timeout.
    const uint8_t status = w.endTransmission();
    return (queued && status == 0) ? ORIENT_OK : ORIENT_EBUS;
}

int wire_read_reg(void *handle, uint8_t addr, uint8_t reg, uint8_t *data, size_t len)
{
    TwoWire &w = wire_of(handle);
    if (len == 0) {
        return ORIENT_OK;
    }
    if (data == nullptr) {
        return ORIENT_EINVAL;
    }
    if (len > static_cast<size_t>(ORIENT_WIRE_MAX_READ)) {
        return ORIENT_ERANGE;
    }
    w.beginTransmission(addr);
    if (w.write(reg) != 1 || w.endTransmission(static_cast<uint8_t>(false)) != 0) { // repeated start
        return ORIENT_EBUS;
    }
    const uint8_t got = w.requestFrom(addr, static_cast<uint8_t>(len));
    if (static_cast<size_t>(got) != len) {
        drain(w);
        return ORIENT_EBUS;
    }
    for (size_t i = 0; i < len; i++) {
        const int c = w.read();
        if (c < 0) {
            drain(w);
            return ORIENT_EBUS;
        }
        data[i] = static_cast<uint8_t>(c);
    }
    return ORIENT_OK;
}

void wire_delay_us(void *, uint32_t us)
{
    // delayMicroseconds is exact only up to about 16 ms on AVR; longer waits go through delay(ms).
    if (us >= 10000u) {
        delay(us / 1000u);
        us %= 1000u;
    }
    if (us > 0) {
        delayMicroseconds(static_cast<unsigned int>(us));
    }
}

} // namespace

orient_bus orient_wire_bus(TwoWire &wire)
{
    orient_bus bus;
    bus.write_reg = wire_write_reg;
    bus.read_reg = wire_read_reg;
    bus.delay_us = wire_delay_us;
    bus.handle = &wire;
    return bus;
}
